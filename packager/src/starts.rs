//! The stored equilibrium starts the package ships (docs/fmu.md#stored-starts): the settled
//! liquid of the FMU's default scene with `preset` empty and at every preset, so that an
//! instance of those scenes starts at once instead of settling for seconds at
//! fmi2ExitInitializationMode. The same solver code settles them here as the library would at
//! run time, so an instance gives the same bits with or without them.
//!
//! Settling them takes tens of seconds, so they are kept between packagings in
//! `<target>/fmu-build/starts/<checksum of the library>/`: a library built from other code has
//! another checksum, and its starts are settled afresh (the older directories are removed).

use std::path::Path;
use std::time::Instant;
use tld_solver::checksum::checksum;
use tld_solver::start::Loaded;
use tld_solver::{Scene, Solver, StoredStart};
use TunedLiquidDamper::tld_model::default_scenes;

/// The stored starts of the default scenes for the library `lib` (one per distinct liquid at
/// rest: the empty preset and `standard` share one): those kept for this library in
/// `<build_dir>/starts/`, the others settled side by side on the machine's threads (the time
/// each took printed to stderr) and kept.
pub fn default_starts(lib: &Path, build_dir: &Path) -> Result<Vec<StoredStart>, String> {
    let so = std::fs::read(lib).map_err(|e| format!("cannot read {}: {e}", lib.display()))?;
    let root = build_dir.join("starts");
    let kept = root.join(format!("{:016x}", checksum(&so)));
    let mut scenes: Vec<(String, Scene)> = Vec::new();
    for scene in default_scenes()? {
        match tld_solver::start::stored_name(&scene) {
            Some(name) if !scenes.iter().any(|(n, _)| *n == name) => scenes.push((name, scene)),
            _ => {}
        }
    }
    let started = Instant::now();
    let starts = std::thread::scope(|s| {
        let runs: Vec<_> = scenes
            .iter()
            .map(|(name, scene)| s.spawn(|| start_of(name, scene, &kept)))
            .collect();
        runs.into_iter()
            .map(|run| {
                run.join()
                    .map_err(|_| "a settling run panicked".to_string())?
            })
            .collect::<Result<Vec<_>, String>>()
    })?;
    eprintln!(
        "{} stored starts in {:.1} s",
        starts.len(),
        started.elapsed().as_secs_f64()
    );
    // only this library's starts are kept
    if let Ok(dirs) = std::fs::read_dir(&root) {
        for d in dirs.flatten().filter(|d| d.path() != kept) {
            let _ = std::fs::remove_dir_all(d.path());
        }
    }
    Ok(starts)
}

/// The stored start `name` of `scene`: the one kept in `kept` if it loads (the checks of
/// [`tld_solver::start::load`]), else settled now and kept there.
fn start_of(name: &str, scene: &Scene, kept: &Path) -> Result<StoredStart, String> {
    let preset = scene.numerics.preset.as_deref().unwrap_or("(none)");
    if let Ok(Loaded::From(path)) = tld_solver::start::load(scene, kept) {
        if let Ok(bytes) = std::fs::read(&path) {
            eprintln!("stored start of preset {preset}: kept from an earlier packaging");
            return Ok(StoredStart {
                name: name.to_string(),
                bytes,
            });
        }
    }
    let t = Instant::now();
    let stored = Solver::stored_start(scene)
        .map_err(|e| format!("preset {preset}: {e}"))?
        .ok_or_else(|| format!("preset {preset}: the default scene does not settle"))?;
    eprintln!(
        "stored start of preset {preset}: settled in {:.1} s",
        t.elapsed().as_secs_f64()
    );
    if let Err(e) = stored.write_to(kept) {
        eprintln!("warning: cannot keep the stored start: {e}");
    }
    Ok(stored)
}
