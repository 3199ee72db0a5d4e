//! Shared helpers of the Rust FMU tests: the FMU under test, packaged once per test process.
//!
//! It is `$TLD_FMU` when set (`./test.sh` packages the shipped FMU once and hands the same file to
//! the Rust and the Python tests), else a fresh package written by `tld_package` (the shipped
//! library built in `target/fmu-build`, portable when cargo-zigbuild is found) into a temporary
//! directory.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::OnceLock;

/// Path of the `TunedLiquidDamper.fmu` under test.
pub fn fmu() -> PathBuf {
    static FMU: OnceLock<(Option<tempfile::TempDir>, PathBuf)> = OnceLock::new();
    FMU.get_or_init(|| {
        if let Some(p) = std::env::var_os("TLD_FMU").filter(|p| !p.is_empty()) {
            return (None, PathBuf::from(p));
        }
        let dir = tempfile::tempdir().expect("tempdir");
        let path = tld_package::package_fmu(dir.path()).expect("package the FMU");
        (Some(dir), path)
    })
    .1
    .clone()
}

/// The bytes of one entry of the FMU under test (e.g. `modelDescription.xml`).
pub fn fmu_entry(name: &str) -> Vec<u8> {
    use std::io::Read;
    let path = fmu();
    let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut zip = zip::ZipArchive::new(file).expect("the FMU is a zip archive");
    let mut entry = zip
        .by_name(name)
        .unwrap_or_else(|e| panic!("{name} in {}: {e}", path.display()));
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).expect("read zip entry");
    bytes
}

/// `binaries/linux64/TunedLiquidDamper.so` of the FMU under test, extracted once per test process.
pub fn shipped_library() -> PathBuf {
    static LIB: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    LIB.get_or_init(|| {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("TunedLiquidDamper.so");
        std::fs::write(&path, fmu_entry("binaries/linux64/TunedLiquidDamper.so"))
            .expect("write the library");
        (dir, path)
    })
    .1
    .clone()
}
