//! # tld-cosim
//!
//! Pure library code for structure–TLD co-simulation (docs/model.md, docs/validation.md V5–V8;
//! thesis chapters 3, 5, 6):
//!
//! * [`tld`] — the [`TldModel`] abstraction a coupling master drives (the FMU wrapper and the SPH
//!   solver implement it elsewhere), plus a rigid-mass TLD and a null TLD.
//! * [`rk`] — the 4th-order Runge–Kutta–Gill integrator (thesis ch. 3, 5, 6).
//! * [`structure`] — SDOF structure (eq. 3.1 / 5.9) and the pendulum TMD (eq. 6.6, 6.33).
//! * [`master`] — explicit staggered substructuring master and recorded time histories (CSV).
//! * [`excitation`] — band-limited white-noise force, transient segments, harmonic and pulse signals,
//!   tabulated records, sinusoidal base motion, sweeps (every time signal of the project).
//! * [`post`] — RMS/peaks, Welch PSD, squared MAF (eq. 3.17), effective damping (eq. 5.11), energy per
//!   cycle (eq. 6.31), per-cycle peak averaging, normalised error (eq. 2.28).
//! * [`mech`] — linear equivalent mechanical model of a rectangular TLD with screens (Tait 2008;
//!   eq. 2.24, 5.13–5.22, 6.27–6.29; docs/model.md), frequency and time domain.
//!
//! Sign convention (docs/fmu.md): x from the left wall to the right wall, z up. A rigidly moving
//! liquid gives `Fx = -m_w ax`; the SDOF structure obeys `Ms Xdd + Cs Xd + Ks X = F_ext + Fx`.

#![warn(missing_docs)]

pub mod config;
pub mod excitation;
pub mod master;
pub mod mech;
pub mod post;
pub mod rk;
pub mod structure;
pub mod tld;

pub use excitation::{
    BandLimitedNoise, BaseMotion, Chirp, HalfSinePulse, Harmonic, Signal, SineBase, Tabulated,
    TransientSegment,
};
pub use master::{CoSimulation, TimeHistory};
pub use mech::{MechanicalTld, RectTank, ScreenDamping};
pub use structure::{PendulumKind, PendulumTmd, Sdof, Structure, StructureSample};
pub use tld::{NoTld, RigidMassTld, TldModel, TldOutput};

/// Complex number type used by the frequency-domain functions (re-exported from `num-complex`).
pub use rustfft::num_complex::Complex64;
