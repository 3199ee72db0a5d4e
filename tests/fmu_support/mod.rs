//! Shared helpers of the `tests/fmu_*.rs` integration tests: the packaged FMU, built once per
//! test process into a temporary directory.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::OnceLock;

/// `libTunedLiquidDamper.so` that cargo built for this test run: the newer of `deps/` (where
/// rustc writes it, next to the test binary) and the profile directory (where cargo copies it,
/// but not always on a rebuild — a stale copy there once hid a fixed bug); built with cargo if
/// neither exists.
pub fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("test exe");
    let deps = exe.parent().expect("target/<profile>/deps");
    let profile_dir = deps.parent().expect("target/<profile>");
    let modified = |p: &PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    [
        deps.join("libTunedLiquidDamper.so"),
        profile_dir.join("libTunedLiquidDamper.so"),
    ]
    .into_iter()
    .filter(|p| p.is_file())
    .max_by_key(modified)
    .unwrap_or_else(|| TunedLiquidDamper::build_library().expect("build libTunedLiquidDamper.so"))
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
