//! Links SUNDIALS and KLU statically into the FMU's shared object, so that an FMU needs nothing
//! installed on the importing machine but the C library.
//!
//! `sundials-sys` and `suitesparse_sys` ask for `-lsundials_idas`, `-lklu`, … as shared libraries
//! (they do for a system SUNDIALS whatever their features say). The linker takes, for each `-l`,
//! the first directory of its search path that holds the library, and in that directory the
//! shared object before the archive. A directory of ours, searched before the system's, that
//! holds only the archives (links to Debian's `.a` files) makes it take the archives for this
//! shared object only: the `kirchhoff` binary, which does not depend on this crate, still links
//! Debian's shared libraries. The archives are listed again at the end of the link, since the
//! libraries ask for them in an order in which some refer back to earlier ones.

use std::path::{Path, PathBuf};

/// The archives the FMU links: SUNDIALS' IDAS (IDA with forward sensitivities; the two export
/// the same `IDA*` functions, and the workspace links IDAS) with its vectors, matrices and
/// solvers, and KLU with the orderings it calls.
const ARCHIVES: &[&str] = &[
    "sundials_idas",
    "sundials_nvecserial",
    "sundials_sunlinsolband",
    "sundials_sunlinsoldense",
    "sundials_sunlinsolpcg",
    "sundials_sunlinsolspbcgs",
    "sundials_sunlinsolspfgmr",
    "sundials_sunlinsolspgmr",
    "sundials_sunlinsolsptfqmr",
    "sundials_sunmatrixband",
    "sundials_sunmatrixdense",
    "sundials_sunmatrixsparse",
    "sundials_sunnonlinsolfixedpoint",
    "sundials_sunnonlinsolnewton",
    "sundials_sunlinsolklu",
    "klu",
    "amd",
    "colamd",
    "btf",
    "suitesparseconfig",
];

/// Where Debian installs them (`libsundials-dev`, `libsuitesparse-dev`).
const SYSTEM_DIRS: &[&str] =
    &["/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib"];

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let dir = out.join("static-libs");
    std::fs::create_dir_all(&dir).expect("create the archives' directory");
    let mut missing = Vec::new();
    for name in ARCHIVES {
        let file = format!("lib{name}.a");
        let Some(src) = SYSTEM_DIRS.iter().map(|d| Path::new(d).join(&file)).find(|p| p.exists()) else {
            missing.push(file);
            continue;
        };
        let link = dir.join(&file);
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&src, &link).expect("link an archive");
    }
    if !missing.is_empty() {
        panic!(
            "kirchhoff-fmi links SUNDIALS and KLU statically, but {} are missing: install Debian's \
             libsundials-dev and libsuitesparse-dev (scripts/setup)",
            missing.join(", ")
        );
    }
    println!("cargo:rustc-link-search=native={}", dir.display());
    // The archives once more, grouped, after everything that refers to them: for the shared
    // object, and for this crate's tests, examples and benchmarks, which the search path above
    // gives the archives too (the benchmark runs `simulate` in its own process).
    let group: Vec<String> = ARCHIVES.iter().map(|n| format!("-l:lib{n}.a")).collect();
    println!("cargo:rustc-link-arg=-Wl,--start-group");
    for a in &group {
        println!("cargo:rustc-link-arg={a}");
    }
    println!("cargo:rustc-link-arg=-Wl,--end-group");
    // No debug information or local symbols in the FMU (the fmi2 entry points stay exported).
    println!("cargo:rustc-cdylib-link-arg=-Wl,--strip-all");
}
