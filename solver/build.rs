//! The fingerprint of the solver's source (`TLD_SOLVER_SOURCE`): a 64-bit FNV-1a hash of every
//! file under `src/` (paths and contents, in path order) and of `Cargo.toml`. A stored start
//! carries it, so a settled liquid is only ever taken by a build of the code that settled it
//! (`src/start.rs`).

use std::path::{Path, PathBuf};

/// The crate's own FNV-1a (a build script cannot use the crate it builds, so the file is
/// compiled into it too).
#[allow(dead_code)]
#[path = "src/checksum.rs"]
mod checksum;

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn main() {
    let mut all = vec![PathBuf::from("Cargo.toml")];
    files(Path::new("src"), &mut all);
    let mut h = checksum::FNV_OFFSET_BASIS;
    for p in &all {
        let name = p.to_string_lossy().replace('\\', "/");
        let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        h = checksum::fnv1a_from(name.as_bytes(), h);
        h = checksum::fnv1a_from(&[0], h);
        h = checksum::fnv1a_from(&bytes, h);
    }
    println!("cargo:rustc-env=TLD_SOLVER_SOURCE={h:016x}");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
}
