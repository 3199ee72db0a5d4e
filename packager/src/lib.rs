//! # tld-package — builds and packages `TunedLiquidDamper.fmu`
//!
//! Kept out of the shipped `tld-fmu` crate: this is the build tool, used by the `tld` CLI
//! (`tld fmu`, `tld demo`), the `tld-package` binary (`./test.sh`, the Python tests) and the Rust
//! FMU tests.
//!
//! * [`library`] — builds the cdylib with the `ship` profile (no debug info) in `<target>/fmu-build`,
//!   portable (glibc [`library::GLIBC_FLOOR`], cargo-zigbuild) when the tools are there;
//! * [`contents`] — `modelDescription.xml` (generated from the FMU's variable table, the one source
//!   of truth), the default scene, `documentation/index.html`, the zip, the checked-in copies;
//! * [`elf`] — the symbol versions and sections of the built library (what it needs to load);
//! * [`date`] — the `generationDateAndTime`: `SOURCE_DATE_EPOCH` if set, else the time of packaging;
//! * [`starts`] — the stored equilibrium starts of the default scene at every preset.
//!
//! The `.fmu` holds `modelDescription.xml`, `binaries/linux64/TunedLiquidDamper.so`,
//! `resources/default_scene.toml`, the stored starts `resources/start/*.start` and
//! `documentation/index.html`.

#![warn(missing_docs)]

pub mod contents;
pub mod date;
pub mod elf;
pub mod library;
pub mod paths;
pub mod starts;

pub use contents::{checked_in_files, write_checked_in_files, write_fmu};
pub use library::{build_library, BuildMode, Library};
pub use paths::{default_out_dir, target_dir, workspace_root};

use std::path::{Path, PathBuf};

/// A written `.fmu` and the library inside it.
#[derive(Clone, Debug)]
pub struct Packaged {
    /// Path of `TunedLiquidDamper.fmu`.
    pub fmu: PathBuf,
    /// The shipped library (as built, before zipping).
    pub library: Library,
}

/// Build the shipped library in `mode` and write `<out_dir>/TunedLiquidDamper.fmu`, dated
/// [`date::packaging_time`].
pub fn package(out_dir: &Path, mode: BuildMode) -> Result<Packaged, String> {
    let generated = date::packaging_time()?;
    let library = build_library(mode)?;
    let starts = starts::default_starts(&library.path, &library::build_dir())?;
    let fmu = write_fmu(&library.path, &starts, out_dir, generated)?;
    Ok(Packaged { fmu, library })
}

/// [`package`] in the mode named by `TLD_FMU_BUILD` (default: portable when possible), printing the
/// library's [`Library::summary`] line to stderr. Returns the path of the `.fmu`.
pub fn package_fmu(out_dir: &Path) -> Result<PathBuf, String> {
    let p = package(out_dir, BuildMode::from_env()?)?;
    eprintln!("{}", p.library.summary());
    Ok(p.fmu)
}
