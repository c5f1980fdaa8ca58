//! Generates the MuJoCo FFI with bindgen from the installed `mujoco/mujoco.h`.
//!
//! MuJoCo 2.2.2 from Debian (`libmujoco-dev`) installs its headers in the
//! system include directory and `libmujoco.so` in the multiarch library
//! directory, with no pkg-config file. Both places can be overridden:
//!
//! - `MUJOCO_INCLUDE_DIR`: the directory that holds `mujoco/mujoco.h`;
//! - `MUJOCO_LIB_DIR`: the directory that holds `libmujoco.so`.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

/// The MuJoCo version this crate binds, as `mjVERSION_HEADER` spells it.
const REQUIRED_HEADER_VERSION: u32 = 222;

const DEFAULT_INCLUDE_DIRS: &[&str] = &["/usr/include", "/usr/local/include"];

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-changed=build.rs");

    let include_dir = find_include_dir();
    let header = include_dir.join("mujoco").join("mujoco.h");
    println!("cargo:rerun-if-changed={}", header.display());
    check_header_version(&header);

    if let Ok(lib_dir) = env::var("MUJOCO_LIB_DIR") {
        println!("cargo:rustc-link-search=native={lib_dir}");
    }
    println!("cargo:rustc-link-lib=dylib=mujoco");
    println!("cargo:include={}", include_dir.display());

    let mujoco_dir = include_dir.join("mujoco");
    let bindings = bindgen::Builder::default()
        .header(header.to_string_lossy())
        .clang_arg(format!("-I{}", include_dir.display()))
        .clang_arg(format!("-I{}", mujoco_dir.display()))
        .allowlist_function("mj.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .default_enum_style(bindgen::EnumVariation::ModuleConsts)
        // a fatal MuJoCo error unwinds (as a Rust panic) through MuJoCo's frames
        .override_abi(bindgen::Abi::CUnwind, ".*")
        .derive_copy(false)
        .derive_debug(false)
        .layout_tests(true)
        .generate()
        .unwrap_or_else(|e| {
            panic!(
                "bindgen could not process {}: {e}\n\
                 bindgen needs libclang: on Debian run `apt-get install libclang-dev clang`",
                header.display()
            )
        });
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("bindings.rs"))
        .expect("write bindings.rs into OUT_DIR");
}

/// The include directory from `MUJOCO_INCLUDE_DIR`, or the first standard one
/// that holds `mujoco/mujoco.h`.
fn find_include_dir() -> PathBuf {
    if let Ok(dir) = env::var("MUJOCO_INCLUDE_DIR") {
        let dir = PathBuf::from(dir);
        if !dir.join("mujoco/mujoco.h").is_file() {
            panic!(
                "MUJOCO_INCLUDE_DIR={} holds no mujoco/mujoco.h; point it at the directory \
                 that contains the `mujoco` header folder",
                dir.display()
            );
        }
        return dir;
    }
    DEFAULT_INCLUDE_DIRS
        .iter()
        .map(PathBuf::from)
        .find(|d| d.join("mujoco/mujoco.h").is_file())
        .unwrap_or_else(|| {
            panic!(
                "MuJoCo 2.2.2 headers not found (looked for mujoco/mujoco.h in {DEFAULT_INCLUDE_DIRS:?}).\n\
                 On Debian 12 run `apt-get install libmujoco-dev`, or set MUJOCO_INCLUDE_DIR and \
                 MUJOCO_LIB_DIR to a MuJoCo 2.2.x installation."
            )
        })
}

/// Fails the build unless the header declares MuJoCo 2.2.x.
fn check_header_version(header: &Path) {
    let text = fs::read_to_string(header)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", header.display()));
    let version = text
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("#define mjVERSION_HEADER")
                .and_then(|v| v.trim().parse::<u32>().ok())
        })
        .unwrap_or_else(|| panic!("{} defines no mjVERSION_HEADER", header.display()));
    if version / 10 != REQUIRED_HEADER_VERSION / 10 {
        panic!(
            "{} is MuJoCo {}.{}.{} but implab binds MuJoCo 2.2.x (mjVERSION_HEADER {REQUIRED_HEADER_VERSION}).\n\
             Install Debian's libmujoco-dev (2.2.2), or set MUJOCO_INCLUDE_DIR / MUJOCO_LIB_DIR \
             to a 2.2.x installation.",
            header.display(),
            version / 100,
            (version / 10) % 10,
            version % 10
        );
    }
}
