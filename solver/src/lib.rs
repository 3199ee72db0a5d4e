//! # tld-solver — explicit ISPH model of a sloshing rectangular tuned liquid damper
//!
//! A 2-D explicit incompressible SPH (ISPH) model of a rectangular tank with damping screens,
//! simulated in the tank frame with the base acceleration as a body force (DESIGN §3, D1–D15).
//! The step is assembled once from the [`Scene`]'s effects (DESIGN §4): no screens → no screen
//! stage, open top → no lid particles, nu = 0 → no viscous pass, probes evaluated only when asked.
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
pub mod clock;
mod gauge;
pub mod kernel;
mod lattice;
mod memory;
mod neighbours;
mod ppe;
pub mod scene;
mod solver;
mod start;
mod state;

pub use blocks::ThreadPolicy;
pub use clock::GRID_TOLERANCE;
pub use memory::OutOfMemory;
pub use ppe::PpeStats;
pub use scene::{bounds, Domain};
pub use scene::{
    ConvergedOptions, DensityOption, ForceMethod, Initial, PressureScheme, Scene, SceneErrors,
    SceneProblem, Screen,
};
pub use solver::{
    BaseAccel, Force, Solver, StepError, BYTES_PER_FLUID, BYTES_PER_WALL, MAX_REFINEMENTS,
};
pub use start::{CACHE_ENTRIES, SETTLE_DAMPING};
pub use state::SolverState;
