//! Generates the MuJoCo FFI with bindgen from the installed `mujoco/mujoco.h`
//! and selects the engine's compatibility layer from the header's version.
//!
//! Two engines are supported:
//!
//! - MuJoCo **2.2.x**, the default: Debian's `libmujoco-dev` (2.2.2) installs
//!   its headers in the system include directory and `libmujoco.so` in the
//!   multiarch library directory, with no pkg-config file;
//! - MuJoCo **4.x** (4.2.0 tested), e.g. the C library and headers of PyPI's
//!   `mujoco-core` wheel unpacked by `scripts/install-mujoco4.sh PREFIX`.
//!
//! The directories are chosen with
//!
//! - `MUJOCO_INCLUDE_DIR`: the directory that holds `mujoco/mujoco.h`;
//! - `MUJOCO_LIB_DIR`: the directory that holds `libmujoco.so` (default when
//!   only `MUJOCO_INCLUDE_DIR` is set: its sibling `lib`, if that holds the
//!   library).
//!
//! The version comes from the header's `mjVERSION_HEADER` (2.x spells 2.2.2
//! as `222`; 3.x and later as `major·10⁶ + minor·10³ + patch`, 4.2.0 as
//! `4002000`). A 4.x header sets the cfg `mujoco_v4`, which selects the
//! crate's `compat` module; nothing else in the crate depends on the version.
//! The library directory is also linked into `OUT_DIR`, so `cargo run` and
//! `cargo test` find a library outside the system's search path by
//! themselves; a binary run directly needs `LD_LIBRARY_PATH` set to it.
//! Dependent build scripts read the engine as `DEP_MUJOCO_VERSION` (e.g.
//! `4.2.0`).

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

const DEFAULT_INCLUDE_DIRS: &[&str] = &["/usr/include", "/usr/local/include"];

// the decoding of `mjVERSION_HEADER`, shared with the crate (and tested there)
#[allow(dead_code)]
#[path = "src/version.rs"]
mod version;

/// A MuJoCo release, decoded from `mjVERSION_HEADER`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Version {
    major: u32,
    minor: u32,
    patch: u32,
}

impl Version {
    /// Decodes `mjVERSION_HEADER` ([`version::decode`]).
    fn from_header(v: u32) -> Self {
        let (major, minor, patch) = version::decode(v);
        Version {
            major,
            minor,
            patch,
        }
    }
}

impl std::fmt::Display for Version {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}.{}", self.major, self.minor, self.patch)
    }
}

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/version.rs");
    println!("cargo::rustc-check-cfg=cfg(mujoco_v4)");

    let include_dir = find_include_dir();
    let header = include_dir.join("mujoco").join("mujoco.h");
    println!("cargo:rerun-if-changed={}", header.display());
    let version = header_version(&header);
    match (version.major, version.minor) {
        (2, 2) => {}
        (4, minor) => {
            if minor != 2 {
                println!(
                    "cargo:warning=MuJoCo {version}: implab is tested on 4.2.x; building with the 4.x layer"
                );
            }
            println!("cargo:rustc-cfg=mujoco_v4");
        }
        _ => panic!(
            "{} is MuJoCo {version}, but implab binds MuJoCo 2.2.x or 4.x.\n\
             Install Debian's libmujoco-dev (2.2.2), or run `scripts/install-mujoco4.sh PREFIX` \
             and set MUJOCO_INCLUDE_DIR=PREFIX/include MUJOCO_LIB_DIR=PREFIX/lib.",
            header.display()
        ),
    }
    println!("cargo:version={version}");

    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Some(lib_dir) = find_lib_dir(&include_dir) {
        println!("cargo:lib_dir={}", lib_dir.display());
        let local = link_into(&lib_dir, &out.join("lib"));
        println!("cargo:rustc-link-search=native={}", local.display());
    } else if version.major != 2 {
        panic!(
            "MuJoCo {version} headers in {} but no MUJOCO_LIB_DIR: set it to the directory that \
             holds that version's libmujoco.so (the system's library is Debian's 2.2.2)",
            include_dir.display()
        );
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
                "MuJoCo headers not found (looked for mujoco/mujoco.h in {DEFAULT_INCLUDE_DIRS:?}).\n\
                 On Debian 12 run `apt-get install libmujoco-dev` (2.2.2), or install 4.x with \
                 `scripts/install-mujoco4.sh PREFIX` and set MUJOCO_INCLUDE_DIR=PREFIX/include \
                 MUJOCO_LIB_DIR=PREFIX/lib."
            )
        })
}

/// The library directory: `MUJOCO_LIB_DIR`, else the include directory's
/// sibling `lib` when `MUJOCO_INCLUDE_DIR` is set and that holds
/// `libmujoco.so`; `None` for the system's library.
fn find_lib_dir(include_dir: &Path) -> Option<PathBuf> {
    if let Ok(dir) = env::var("MUJOCO_LIB_DIR") {
        let dir = PathBuf::from(dir);
        if !dir.join("libmujoco.so").exists() {
            panic!("MUJOCO_LIB_DIR={} holds no libmujoco.so", dir.display());
        }
        return Some(dir);
    }
    env::var_os("MUJOCO_INCLUDE_DIR")?;
    let sibling = include_dir.parent()?.join("lib");
    sibling.join("libmujoco.so").exists().then_some(sibling)
}

/// Links every `libmujoco.so*` of `lib_dir` into `local` (under `OUT_DIR`),
/// and returns `local`: Cargo adds link-search directories inside its target
/// directory to the library path of `cargo run` and `cargo test`.
fn link_into(lib_dir: &Path, local: &Path) -> PathBuf {
    let lib_dir = fs::canonicalize(lib_dir)
        .unwrap_or_else(|e| panic!("cannot resolve {}: {e}", lib_dir.display()));
    fs::create_dir_all(local).unwrap_or_else(|e| panic!("cannot create {}: {e}", local.display()));
    let entries =
        fs::read_dir(&lib_dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", lib_dir.display()));
    for entry in entries.flatten() {
        let name = entry.file_name();
        if !name.to_string_lossy().starts_with("libmujoco.so") {
            continue;
        }
        let link = local.join(&name);
        let _ = fs::remove_file(&link);
        std::os::unix::fs::symlink(lib_dir.join(&name), &link).unwrap_or_else(|e| {
            panic!(
                "cannot link {} to {}: {e}",
                link.display(),
                lib_dir.display()
            )
        });
        println!("cargo:rerun-if-changed={}", lib_dir.join(&name).display());
    }
    local.to_path_buf()
}

/// The version the header declares in `mjVERSION_HEADER`.
fn header_version(header: &Path) -> Version {
    let text = fs::read_to_string(header)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", header.display()));
    let raw = text
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("#define mjVERSION_HEADER")
                .and_then(|v| v.trim().parse::<u32>().ok())
        })
        .unwrap_or_else(|| panic!("{} defines no mjVERSION_HEADER", header.display()));
    Version::from_header(raw)
}
