//! The TLD abstraction driven by a coupling master (docs/fmu.md, docs/model.md).
//!
//! A TLD receives the absolute tank acceleration (`ax` along the tank length, `az` up, gravity
//! excluded) held over a communication step and returns the force of the liquid on the tank and the
//! wave heights at the end of that step — exactly the FMU contract of docs/fmu.md (`ax`, `az`
//! inputs; `Fx`, `Fz`, `eta_left`, `eta_center`, `eta_right` outputs). The FMU wrapper and the SPH
//! solver implement [`TldModel`] outside this crate; here live a rigid-mass TLD, a null TLD and (in
//! [`crate::mech`]) the linear equivalent mechanical TLD.

/// Outputs of a TLD after a step (docs/fmu.md output variables).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TldOutput {
    /// Horizontal force of the liquid on the tank, N (rigid liquid: `Fx = -m_w ax`).
    pub fx: f64,
    /// Vertical force of the liquid on the tank, N (at rest `Fz = -rho g h L b`).
    pub fz: f64,
    /// Free-surface elevation above still level at x = 0.05 L, 0.5 L, 0.95 L, m
    /// (`eta_left`, `eta_center`, `eta_right`).
    pub eta: [f64; 3],
}

/// A tuned liquid damper seen as a co-simulation slave (one FMU instance, one SPH tank, a model).
pub trait TldModel {
    /// Advance the TLD by `dt` seconds with the absolute tank accelerations `ax`, `az` (m/s²) held
    /// over the step; return the outputs at the end of the step. An `Err` aborts the co-simulation
    /// (e.g. `fmi2Error`, a lost tank, a NaN).
    fn step(&mut self, dt: f64, ax: f64, az: f64) -> Result<TldOutput, String>;

    /// Outputs at t = 0, before the first step (liquid at rest: `Fx = 0`, `Fz = -m_w g`). The master
    /// holds these over the first structure step. Default: all zero.
    fn initial_output(&mut self) -> Result<TldOutput, String> {
        Ok(TldOutput::default())
    }
}

impl<T: TldModel + ?Sized> TldModel for Box<T> {
    fn step(&mut self, dt: f64, ax: f64, az: f64) -> Result<TldOutput, String> {
        (**self).step(dt, ax, az)
    }
    fn initial_output(&mut self) -> Result<TldOutput, String> {
        (**self).initial_output()
    }
}

impl<T: TldModel + ?Sized> TldModel for &mut T {
    fn step(&mut self, dt: f64, ax: f64, az: f64) -> Result<TldOutput, String> {
        (**self).step(dt, ax, az)
    }
    fn initial_output(&mut self) -> Result<TldOutput, String> {
        (**self).initial_output()
    }
}

/// No TLD: zero force, zero wave heights (bare structure; "TLD force switched off").
#[derive(Debug, Clone, Copy, Default)]
pub struct NoTld;

impl TldModel for NoTld {
    fn step(&mut self, _dt: f64, _ax: f64, _az: f64) -> Result<TldOutput, String> {
        Ok(TldOutput::default())
    }
}

/// A frozen (rigid) liquid of mass `m_w`: `Fx = -m_w ax`, `Fz = -m_w (g + az)` (docs/fmu.md sign
/// convention; the V4 rigid-liquid limit). Coupled to an SDOF it must shift the natural
/// frequency to `sqrt(Ks / (Ms + m_w))`.
#[derive(Debug, Clone, Copy)]
pub struct RigidMassTld {
    /// Liquid mass, kg.
    pub m_w: f64,
    /// Gravitational acceleration, m/s².
    pub g: f64,
}

impl RigidMassTld {
    /// A rigid liquid of mass `m_w` (kg) under `g = 9.81 m/s²`.
    pub fn new(m_w: f64) -> Self {
        Self { m_w, g: 9.81 }
    }
}

impl TldModel for RigidMassTld {
    fn step(&mut self, _dt: f64, ax: f64, az: f64) -> Result<TldOutput, String> {
        if !(ax.is_finite() && az.is_finite()) {
            return Err(format!(
                "RigidMassTld: non-finite input ax = {ax}, az = {az}"
            ));
        }
        Ok(TldOutput {
            fx: -self.m_w * ax,
            fz: -self.m_w * (self.g + az),
            eta: [0.0; 3],
        })
    }
    fn initial_output(&mut self) -> Result<TldOutput, String> {
        Ok(TldOutput {
            fx: 0.0,
            fz: -self.m_w * self.g,
            eta: [0.0; 3],
        })
    }
}
