//! # tld-fmu — the tuned liquid damper as an FMI 2.0 Co-Simulation FMU
//!
//! A `cdylib` (`TunedLiquidDamper.so`) exporting the 34 FMI 2.0 co-simulation functions around
//! [`tld_solver::Solver`]. Building and packaging `TunedLiquidDamper.fmu` is the separate crate
//! `tld-package` (`packager/`), so nothing of it is shipped.
//!
//! * [`shell`] — the generic FMI shell, which knows nothing of tanks: the mode table of the FMI
//!   functions ([`shell::modes`]), value storage by typed value reference and the get/set
//!   dispatch, logging through the host's callback ([`shell::logging`]), resource locations
//!   ([`shell::resources`]), the serialized FMU state ([`shell::state_format`]);
//! * [`tld_model`] — the model behind the shell: parameters → [`tld_solver::Scene`], the solver
//!   built at initialization, doStep, the outputs, the solver's part of a state;
//! * [`vars`] — the variable table with its typed value-reference constants, the single source
//!   of truth for names, value references, get/set dispatch, parameter mapping onto the scene
//!   and the generated `modelDescription.xml`;
//! * [`model_description`] — the XML and its content-hash GUID;
//! * [`checksum`] — the checksum that seals serialized FMU states, the FNV-1a content hash
//!   (`tld_solver::checksum`, which also seals the stored starts);
//! * `exports` — the thin `extern "C"` layer (catch_unwind around every entry point, the mode
//!   table checked first);
//! * [`handles`] — the registries of live instances and FMU states;
//! * [`pool`] — the thread pool of the solver's parallel loops, the host's thread as worker 0;
//! * `testing` (feature `testing`) — the FMI call sequence for this crate's tests and benchmarks.
//!
//! Interface (docs/fmu.md, "Variables"): inputs `ax`, `az` (m/s2, absolute tank acceleration, gravity
//! excluded); outputs `Fx`, `Fz` (N, liquid on tank, times b; `Fz = -rho g h L b` at rest),
//! `eta_left`, `eta_center`, `eta_right` (m, D14 probes at 0.05 L, 0.5 L, 0.95 L),
//! `fluid_inside` (1); parameters `L b h H ceiling screens Cl Cm dp h_dp dt rho nu g scene preset`.

#![warn(missing_docs)]
#![allow(non_snake_case)] // the crate name is the FMI model identifier

pub use tld_solver::checksum;
pub mod exports;
pub mod ffi;
pub mod handles;
pub mod model_description;
pub mod pool;
pub mod shell;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod tld_model;
pub mod vars;

/// One instance of this FMU: the generic shell over the tuned-liquid-damper model.
pub type Component = shell::Instance<tld_model::TldModel>;

/// A saved state of this FMU (what an `fmi2FMUstate` holds).
pub type FmuState = shell::state_format::SavedState<tld_solver::SolverState>;

pub use model_description::{guid, model_description_xml, MODEL_IDENTIFIER};
