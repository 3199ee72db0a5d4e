//! The commands of `tld`: each module parses its arguments, calls the `tld` library and prints;
//! none uses another.

pub mod bench;
pub mod cosim;
pub mod demo;
pub mod fmu;
pub mod run;
pub mod soak;
pub mod study;
pub mod sweep;

use std::path::{Path, PathBuf};
use tld_solver::Scene;

/// The scene at `path`, or `default` when none is given.
pub fn load_scene(path: &Option<PathBuf>, default: Scene) -> Result<Scene, String> {
    match path {
        Some(p) => Scene::from_file(p),
        None => Ok(default),
    }
}

/// `wrote A, B, …`.
pub fn print_written(files: &[impl AsRef<Path>]) {
    let names: Vec<String> = files
        .iter()
        .map(|f| f.as_ref().display().to_string())
        .collect();
    println!("wrote {}", names.join(", "));
}
