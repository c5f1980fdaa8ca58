//! implab command-line interface (placeholder while the workspace is assembled).
fn main() {}
