//! # tld-solver — explicit ISPH model of a sloshing rectangular tuned liquid damper
//!
//! A 2-D explicit incompressible SPH (ISPH) model of a rectangular tank with damping screens,
//! simulated in the tank frame with the base acceleration as a body force; docs/model.md gives
//! the formulation (D1–D15) and what the code adds to it.
//!
//! Its parts: [`Solver`] (module `solver`) owns the particles (module `fluid`: the fluid's
//! state, the wall particles, a step's scratch), the numerical parameters (`params`), the
//! neighbour lists (`neighbours`) and the effects of its scene — screens (`screens`),
//! containment (`containment`), probes (`probes`) — and runs the passes of a step (`step`, or
//! the converged pressure step of `ppe`) on the step grid of `clock`, from the equilibrium start
//! of [`start`] (settled once per process and scene, or loaded from a stored start). [`checksum`]
//! seals byte formats. [`SolverState`] (module `state`) is a snapshot of the dynamic state and its byte
//! format. The step is assembled from the [`Scene`]'s effects: no screens → no screen stage,
//! open top → no lid particles, nu = 0 → no viscous term, no buffer zone or reflection → passes
//! compiled without them, probes evaluated only when asked.
//!
//! ```no_run
//! use tld_solver::{Scene, Solver, BaseAccel};
//! let mut tld = Solver::new(&Scene::t3_with_screens()).unwrap();
//! tld.advance(0.01, BaseAccel { ax: 0.1, az: 0.0 }).unwrap();
//! let f = tld.force();
//! println!("Fx = {} N, Fz = {} N, eta = {:?} m", f.fx, f.fz, tld.probe_elevations());
//! ```

#![warn(missing_docs)]
mod blocks;
pub mod checksum;
pub mod clock;
mod containment;
mod fluid;
pub mod kernel;
mod lattice;
mod memory;
mod neighbours;
pub mod num;
mod params;
mod ppe;
mod probes;
pub mod scene;
mod screens;
mod solver;
pub mod start;
mod state;
mod step;
mod tank;

pub use blocks::ThreadPolicy;
pub use clock::GRID_TOLERANCE;
pub use memory::{OutOfMemory, BYTES_PER_FLUID, BYTES_PER_WALL};
pub use num::{num, Compact};
pub use ppe::PpeStats;
pub use scene::{bounds, Domain, MIN_DT};
pub use scene::{
    ConvergedOptions, DensityOption, ForceMethod, Initial, PressureScheme, Scene, SceneErrors,
    SceneProblem, Screen,
};
pub use solver::{Solver, StepError, MAX_REFINEMENTS};
pub use start::{StoredStart, CACHE_ENTRIES, SETTLE_DAMPING};
pub use state::SolverState;
pub use tank::{BaseAccel, Force};
