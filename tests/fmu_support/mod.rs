//! Shared helpers of the `tests/fmu_*.rs` integration tests: the packaged FMU, built once per
//! test process into a temporary directory.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::OnceLock;

/// `libTunedLiquidDamper.so` next to the test binary's profile directory (cargo builds the
/// cdylib as a dev-dependency of the root package); built with cargo if missing.
pub fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("test exe");
    let profile_dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target/<profile>");
    let lib = profile_dir.join("libTunedLiquidDamper.so");
    if lib.is_file() {
        lib
    } else {
        TunedLiquidDamper::build_library().expect("build libTunedLiquidDamper.so")
    }
}

/// Path of a freshly packaged `TunedLiquidDamper.fmu` (one per test process).
pub fn fmu() -> PathBuf {
    static FMU: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    FMU.get_or_init(|| {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = TunedLiquidDamper::package_fmu_with_library(&library(), dir.path())
            .expect("package FMU");
        (dir, path)
    })
    .1
    .clone()
}
