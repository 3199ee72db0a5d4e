//! The equilibrium start of the `tld` commands' solvers through the start cache
//! (docs/fmu.md#the-start-cache): with `TLD_START_CACHE=DIR` a command whose scene settles keeps
//! the settled liquid in DIR, and later processes (the same command again, a sweep's other
//! workers, an FMU instance of the same scene) start from it with the same bits instead of
//! settling it again. Without the variable the solver settles as [`Solver::new`] does.

use tld_solver::start::{self, Note};
use tld_solver::{Scene, Solver};

/// The solver of `scene` at rest, its equilibrium start taken from the start cache if the cache
/// holds it, else settled and kept there ([`start::with_start`]). `note` receives one line per
/// file taken or written and a `warning:` line for a file it cannot take (the scene then
/// settles) or cannot write.
pub fn solver(scene: &Scene, note: impl Fn(String)) -> Result<Solver, String> {
    let mut lines = |n: Note| match n {
        Note::Event(l) => note(l),
        Note::Warning(l) => note(format!("warning: {l}")),
    };
    start::with_start(scene, None, &mut lines, || {
        Solver::new(scene).map_err(|e| e.to_string())
    })
}
