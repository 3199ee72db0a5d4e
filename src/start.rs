//! The equilibrium start of the `tld` commands' solvers through the start cache
//! (docs/fmu.md#the-start-cache): with `TLD_START_CACHE=DIR` a command whose scene settles keeps
//! the settled liquid in DIR, and later processes (the same command again, a sweep's other
//! workers, an FMU instance of the same scene) start from it with the same bits instead of
//! settling it again. Without the variable the solver settles as [`Solver::new`] does.

use tld_solver::start::{self, Loaded};
use tld_solver::{Scene, Solver};

/// The solver of `scene` at rest, its equilibrium start taken from the start cache if the cache
/// holds it, else settled and kept there. `note` receives one line per file taken or written and
/// a `warning:` line for a file it cannot take (the scene then settles) or cannot write.
pub fn solver(scene: &Scene, note: impl Fn(String)) -> Result<Solver, String> {
    let Some(dir) = start::cache_dir() else {
        return Solver::new(scene).map_err(|e| e.to_string());
    };
    let settles = match start::load(scene, &dir) {
        Ok(Loaded::From(path)) => {
            note(format!(
                "equilibrium start from the start cache {}",
                path.display()
            ));
            false
        }
        Ok(Loaded::Cached | Loaded::NotSettled) => false,
        Ok(Loaded::Absent) => true,
        Err(e) => {
            note(format!(
                "warning: {e}; the equilibrium start settles the scene"
            ));
            true
        }
    };
    let solver = Solver::new(scene).map_err(|e| e.to_string())?;
    if settles {
        match start::keep(scene, &dir) {
            Ok(Some(path)) => note(format!(
                "kept the settled start in the start cache {}",
                path.display()
            )),
            Ok(None) => {}
            Err(e) => note(format!(
                "warning: cannot keep the settled start ({}): {e}",
                start::CACHE_ENV
            )),
        }
    }
    Ok(solver)
}
