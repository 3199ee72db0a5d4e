//! # tld — the library behind the `tld` command
//!
//! Everything the command line does, as library code the examples and tests use too:
//!
//! * [`fmu_host`] — a small FMI 2.0 Co-Simulation importer for `TunedLiquidDamper.fmu`
//!   ([`fmu_host::FmuTld`], a [`tld_cosim::TldModel`]) and [`fmu_host::ensure_fmu`];
//! * [`solver_tld`] — the SPH solver as an in-process [`tld_cosim::TldModel`] (no FMI layer);
//! * [`mechanical`] — a scene's linear mechanical model and first sloshing frequency (eq. 2.24);
//! * experiments: [`run`] (a standalone run with the scene's excitation), [`sweep`] (frequency
//!   sweeps beside the mechanical model), [`cosim`] (structure–TLD cases through the FMU),
//!   [`demo`] (the main job), [`soak`] (the containment soak), [`study`] (accuracy–cost) and
//!   [`mod@bench`] (wall time per simulated second) and [`peer`] (beside a registry peer);
//! * [`mod@start`] — the equilibrium start through the start cache (`TLD_START_CACHE`);
//! * output: [`table`] (CSV with units in the headers), [`plot`] (SVG/PNG), [`progress`] (bars).
//!
//! ```no_run
//! use tld::fmu_host::{ensure_fmu, FmuTld, Param};
//! use tld_cosim::{BandLimitedNoise, CoSimulation, Sdof};
//!
//! let fmu = ensure_fmu(false)?;
//! let tld = FmuTld::load(&fmu, "tld", &[("preset", Param::Str("draft".into()))], false)?;
//! let sdof = Sdof::thesis_random().with_force(BandLimitedNoise::thesis(165.0, 1));
//! let mut sim = CoSimulation::new(sdof, tld, 1e-3);
//! sim.run_until(10.0, |_| {})?;
//! # Ok::<(), String>(())
//! ```

#![warn(missing_docs)]

pub mod bench;
pub mod cosim;
pub mod demo;
pub mod fmu_host;
pub mod mechanical;
pub mod peer;
pub mod plot;
pub mod progress;
pub mod run;
pub mod soak;
pub mod solver_tld;
pub mod start;
pub mod study;
pub mod sweep;
pub mod table;
