//! # tld-fmu — the tuned liquid damper as an FMI 2.0 Co-Simulation FMU
//!
//! A `cdylib` (`TunedLiquidDamper.so`) exporting the 34 FMI 2.0 co-simulation functions around
//! [`tld_solver::Solver`]. Building and packaging `TunedLiquidDamper.fmu` is the separate crate
//! `tld-package` (`packager/`), so nothing of it is shipped.
//!
//! * [`vars`] — the variable table, the single source of truth for get/set dispatch, parameter
//!   mapping onto the [`tld_solver::Scene`] and the generated `modelDescription.xml`;
//! * [`model_description`] — the XML and its content-hash GUID;
//! * [`instance`] — one instance: state machine, parameter precedence, logging, FMU states;
//! * [`checksum`] — the checksum that seals serialized FMU states;
//! * `exports` — the thin `extern "C"` layer (catch_unwind around every entry point);
//! * [`handles`] — the registries of live instances and FMU states;
//! * [`pool`] — the thread pool of the solver's parallel loops, the host's thread as worker 0;
//! * `testing` (feature `testing`) — the FMI call sequence for this crate's tests and benchmarks.
//!
//! Interface contract (DESIGN §2): inputs `ax`, `az` (m/s2, absolute tank acceleration, gravity
//! excluded); outputs `Fx`, `Fz` (N, liquid on tank, times b; `Fz = -rho g h L b` at rest),
//! `eta_left`, `eta_center`, `eta_right` (m, D14 probes at 0.05 L, 0.5 L, 0.95 L),
//! `fluid_inside` (1); parameters `L b h H ceiling screens Cl Cm dp h_dp dt rho nu g scene preset`.

#![warn(missing_docs)]
#![allow(non_snake_case)] // the crate name is the FMI model identifier

pub mod checksum;
pub mod exports;
pub mod ffi;
pub mod handles;
pub mod instance;
pub mod model_description;
pub mod pool;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod vars;

pub use model_description::{guid, model_description_xml, MODEL_IDENTIFIER};
