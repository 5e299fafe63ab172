//! Tells the wrapper which SUNDIALS API it is compiled against.
//!
//! `sundials-sys` sets `cfg(sundials_version_major = "6" | "7")` for itself only (a build script's
//! `rustc-cfg` never reaches dependents, and it exports no `DEP_SUNDIALS_*` metadata), so the
//! wrapper derives the same cfg from its own `vendored` feature: that feature turns on
//! `sundials-sys/build_libraries`, which always builds the SUNDIALS 7 bundled with
//! `sundials-sys`; without it `sundials-sys` binds the system (Debian) SUNDIALS 6. `src/lib.rs`
//! checks the choice against the bound headers' `SUNDIALS_VERSION_MAJOR` at compile time.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(sundials_version_major, values(\"6\", \"7\"))");
    let major = if std::env::var_os("CARGO_FEATURE_VENDORED").is_some() { "7" } else { "6" };
    println!("cargo::rustc-cfg=sundials_version_major=\"{major}\"");
    println!("cargo::rerun-if-changed=build.rs");
}
