//! The shipped `libTunedLiquidDamper.so`: built with cargo's `ship` profile (release without debug
//! info) into its own target directory, `<target>/fmu-build`, so that building it never touches the
//! artifacts of the `tld` CLI or of the tests in `<target>/release` (the cdylib's rlib has no hash
//! in its name: a build with other flags in the same directory would replace it and make cargo
//! rebuild everything that depends on it).
//!
//! With `cargo-zigbuild` (on `PATH` or in the workspace's `.venv/bin`, where `./test.sh` installs
//! it with the `ziglang` wheel) the library is linked against glibc [`GLIBC_FLOOR`], so it loads on
//! any x86-64 Linux with glibc 2.17 or newer (RHEL/CentOS 7 on); without it, natively against the
//! build machine's glibc.

use crate::elf::{self, ElfInfo};
use crate::paths::{target_dir, workspace_root};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;
use TunedLiquidDamper::MODEL_IDENTIFIER;

/// The glibc a portable build links against (the oldest that Rust's standard library supports).
pub const GLIBC_FLOOR: (u32, u32) = (2, 17);

/// The cargo profile of the shipped library (workspace `Cargo.toml`: release, no debug info).
pub const PROFILE: &str = "ship";

/// The target triple of a portable build (FMI platform `linux64`).
pub const PORTABLE_TARGET: &str = "x86_64-unknown-linux-gnu";

/// How to build: `TLD_FMU_BUILD` = `auto` (default: portable when cargo-zigbuild is found, else
/// native), `portable` (an error without cargo-zigbuild) or `native`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuildMode {
    /// Portable when the tools are there, native otherwise.
    Auto,
    /// Linked against glibc [`GLIBC_FLOOR`] with cargo-zigbuild; an error without it.
    Portable,
    /// Linked against the build machine's glibc.
    Native,
}

impl BuildMode {
    /// The mode named by `TLD_FMU_BUILD` (unset or empty: [`BuildMode::Auto`]).
    pub fn from_env() -> Result<Self, String> {
        match std::env::var("TLD_FMU_BUILD").unwrap_or_default().as_str() {
            "" | "auto" => Ok(Self::Auto),
            "portable" => Ok(Self::Portable),
            "native" => Ok(Self::Native),
            other => Err(format!(
                "TLD_FMU_BUILD = {other:?}: expected auto, portable or native"
            )),
        }
    }
}

/// A built shared library and what it needs to load.
#[derive(Clone, Debug)]
pub struct Library {
    /// Path of `libTunedLiquidDamper.so`.
    pub path: PathBuf,
    /// Linked against glibc [`GLIBC_FLOOR`] (cargo-zigbuild) rather than the build machine's.
    pub portable: bool,
    /// File size in bytes.
    pub size: u64,
    /// Its sections and needed symbol versions.
    pub elf: ElfInfo,
}

impl Library {
    /// One line for the user: how it was built, its size and the glibc it needs.
    pub fn summary(&self) -> String {
        let glibc = self
            .elf
            .max_glibc()
            .map_or("no versioned glibc symbol".into(), |(a, b)| {
                format!("needs glibc ≥ {a}.{b}")
            });
        let how = if self.portable {
            format!(
                "portable build (cargo-zigbuild, glibc {}.{})",
                GLIBC_FLOOR.0, GLIBC_FLOOR.1
            )
        } else {
            "native build (this machine's glibc; for older Linux, cargo-zigbuild on PATH or in \
             .venv/bin, which ./test.sh installs)"
                .into()
        };
        format!(
            "FMU library: {how}, {:.2} MB, {glibc}",
            self.size as f64 / 1e6
        )
    }
}

/// `cargo-zigbuild` and the directory to put first on the child's `PATH` (the `.venv/bin` it was
/// found in, whose `python3 -m ziglang` is its zig), if it can be found on this host.
fn find_zigbuild() -> Option<(PathBuf, Option<PathBuf>)> {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        return None;
    }
    let on_path = std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join("cargo-zigbuild"))
            .find(|f| f.is_file())
    });
    if let Some(f) = on_path {
        return Some((f, None));
    }
    let venv = workspace_root().join(".venv").join("bin");
    let f = venv.join("cargo-zigbuild");
    f.is_file().then_some((f, Some(venv)))
}

/// Whether a portable build is possible here (cargo-zigbuild found).
pub fn portable_available() -> bool {
    find_zigbuild().is_some()
}

/// The build directory of the shipped library: `<target>/fmu-build`.
pub fn build_dir() -> PathBuf {
    target_dir().join("fmu-build")
}

fn run(mut cmd: Command, what: &str) -> Result<(), String> {
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run {what}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

/// Build the shipped library in `mode` (see [`BuildMode`]) and inspect it.
pub fn build_library(mode: BuildMode) -> Result<Library, String> {
    let cargo: OsString = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let zig = match mode {
        BuildMode::Native => None,
        BuildMode::Auto => find_zigbuild(),
        BuildMode::Portable => Some(find_zigbuild().ok_or(
            "TLD_FMU_BUILD=portable: cargo-zigbuild not found on PATH or in .venv/bin \
             (./test.sh installs it, or: pip install cargo-zigbuild ziglang)",
        )?),
    };
    let common = [
        "--profile",
        PROFILE,
        "-p",
        "tld-fmu",
        "--lib",
        "--target-dir",
    ];
    let dir = build_dir();
    let file = format!("lib{MODEL_IDENTIFIER}.so");
    let portable = zig.is_some();
    let path = if let Some((zigbuild, venv)) = zig {
        let mut cmd = Command::new(&zigbuild);
        cmd.arg("zigbuild")
            .args(common)
            .arg(&dir)
            .arg("--target")
            .arg(format!(
                "{PORTABLE_TARGET}.{}.{}",
                GLIBC_FLOOR.0, GLIBC_FLOOR.1
            ))
            .env("CARGO", &cargo)
            .current_dir(workspace_root());
        if let Some(venv) = venv {
            let path = std::env::var_os("PATH").unwrap_or_default();
            let dirs = std::iter::once(venv).chain(std::env::split_paths(&path));
            cmd.env(
                "PATH",
                std::env::join_paths(dirs).map_err(|e| format!("PATH: {e}"))?,
            );
        }
        run(cmd, "cargo zigbuild -p tld-fmu")?;
        dir.join(PORTABLE_TARGET).join(PROFILE).join(file)
    } else {
        let mut cmd = Command::new(&cargo);
        cmd.arg("build")
            .args(common)
            .arg(&dir)
            .current_dir(workspace_root());
        run(cmd, "cargo build -p tld-fmu")?;
        dir.join(PROFILE).join(file)
    };
    inspect_library(&path, portable)
}

/// Read and inspect an already built library.
pub fn inspect_library(path: &Path, portable: bool) -> Result<Library, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let elf = elf::inspect(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Library {
        path: path.to_path_buf(),
        portable,
        size: bytes.len() as u64,
        elf,
    })
}
