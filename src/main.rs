//! The `implab` command line: [`implab::cli`] with the built-in controllers.

fn main() -> std::process::ExitCode {
    implab::cli::main()
}
