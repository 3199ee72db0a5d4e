//! Structure models for substructuring (docs/model.md; thesis eq. 3.1 / 5.9 SDOF, eq. 6.6–6.9
//! pendulum TMD, eq. 6.33 small-angle pendulum), each integrated by Runge–Kutta–Gill
//! ([`crate::rk`]).

use crate::excitation::{BaseMotion, Fixed, Signal, Zero};
use crate::rk::rk_gill_step;
use crate::tld::TldOutput;

/// State snapshot of a structure for recording.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StructureSample {
    /// Generalised coordinate (SDOF: X, m; pendulum: θ, rad).
    pub q: f64,
    /// Its rate (m/s or rad/s).
    pub qd: f64,
    /// Horizontal tank displacement, m (SDOF: X; pendulum: `Lp sin θ` relative to the base).
    pub x: f64,
    /// Horizontal tank velocity relative to the ground/base, m/s.
    pub xd: f64,
    /// Vertical tank displacement, m (pendulum: `Lp (1 − cos θ)`).
    pub z: f64,
    /// Absolute horizontal tank acceleration, m/s² (the TLD input `ax`).
    pub ax: f64,
    /// Absolute vertical tank acceleration, m/s² (the TLD input `az`).
    pub az: f64,
    /// Excitation value: SDOF `F_ext`, N; pendulum base displacement `Xg`, m.
    pub excitation: f64,
    /// Second excitation value: pendulum base acceleration `Xg_dd`, m/s²; SDOF 0.
    pub excitation_acc: f64,
}

/// A structure carrying a TLD, advanced by the staggered master ([`crate::master`]).
pub trait Structure {
    /// Advance from `t` to `t + dt` with the TLD outputs `tld` held over the step.
    fn step(&mut self, t: f64, dt: f64, tld: &TldOutput);
    /// Absolute tank acceleration `(ax, az)` at time `t` for the current state with `tld` held.
    fn tank_acceleration(&self, t: f64, tld: &TldOutput) -> (f64, f64);
    /// State snapshot at time `t` with `tld` held.
    fn sample(&self, t: f64, tld: &TldOutput) -> StructureSample;
    /// Column name and unit of [`StructureSample::excitation`] for CSV headers.
    fn excitation_label(&self) -> &'static str {
        "F_ext [N]"
    }
}

impl<S: Structure + ?Sized> Structure for Box<S> {
    fn step(&mut self, t: f64, dt: f64, tld: &TldOutput) {
        (**self).step(t, dt, tld)
    }
    fn tank_acceleration(&self, t: f64, tld: &TldOutput) -> (f64, f64) {
        (**self).tank_acceleration(t, tld)
    }
    fn sample(&self, t: f64, tld: &TldOutput) -> StructureSample {
        (**self).sample(t, tld)
    }
    fn excitation_label(&self) -> &'static str {
        (**self).excitation_label()
    }
}

/// Single-degree-of-freedom structure `Ms Xdd + Cs Xd + Ks X = F_ext(t) + Fx` (eq. 3.1 / 5.9,
/// docs/fmu.md), the TLD at the structure's modal coordinate.
pub struct Sdof {
    /// Generalised mass Ms, kg (structure without the liquid).
    pub ms: f64,
    /// Generalised damping Cs, N s/m.
    pub cs: f64,
    /// Generalised stiffness Ks, N/m.
    pub ks: f64,
    /// Displacement X, m.
    pub x: f64,
    /// Velocity Xd, m/s.
    pub v: f64,
    force: Box<dyn Signal>,
}

impl Sdof {
    /// Structure at rest with no external force.
    pub fn new(ms: f64, cs: f64, ks: f64) -> Self {
        Self {
            ms,
            cs,
            ks,
            x: 0.0,
            v: 0.0,
            force: Box::new(Zero),
        }
    }

    /// The thesis's 'Random' structure, Table 3.1: Ms = 4480 kg, Cs = 31 N s/m, Ks = 55 100 N/m.
    pub fn thesis_random() -> Self {
        Self::new(4480.0, 31.0, 55100.0)
    }

    /// Set the external force `F_ext(t)`.
    pub fn with_force(mut self, force: impl Signal + 'static) -> Self {
        self.force = Box::new(force);
        self
    }

    /// Set the initial state.
    pub fn with_state(mut self, x: f64, v: f64) -> Self {
        self.x = x;
        self.v = v;
        self
    }

    /// Natural frequency `sqrt(Ks/Ms)`, rad/s.
    pub fn omega(&self) -> f64 {
        (self.ks / self.ms).sqrt()
    }

    /// Damping ratio `Cs / (2 sqrt(Ks Ms))`.
    pub fn zeta(&self) -> f64 {
        self.cs / (2.0 * (self.ks * self.ms).sqrt())
    }

    /// External force at `t`, N.
    pub fn force(&self, t: f64) -> f64 {
        self.force.value(t)
    }

    fn accel(&self, t: f64, x: f64, v: f64, fx: f64) -> f64 {
        (self.force.value(t) + fx - self.cs * v - self.ks * x) / self.ms
    }
}

impl Structure for Sdof {
    fn step(&mut self, t: f64, dt: f64, tld: &TldOutput) {
        let fx = tld.fx;
        let y = rk_gill_step(
            |tt, y: &[f64; 2]| [y[1], self.accel(tt, y[0], y[1], fx)],
            t,
            &[self.x, self.v],
            dt,
        );
        self.x = y[0];
        self.v = y[1];
    }
    fn tank_acceleration(&self, t: f64, tld: &TldOutput) -> (f64, f64) {
        (self.accel(t, self.x, self.v, tld.fx), 0.0)
    }
    fn sample(&self, t: f64, tld: &TldOutput) -> StructureSample {
        StructureSample {
            q: self.x,
            qd: self.v,
            x: self.x,
            xd: self.v,
            z: 0.0,
            ax: self.accel(t, self.x, self.v, tld.fx),
            az: 0.0,
            excitation: self.force.value(t),
            excitation_acc: 0.0,
        }
    }
}

/// Which pendulum equation of motion to integrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PendulumKind {
    /// Eq. 6.6, no small-angle simplification; TLD inputs of eq. 6.9 with vertical motion.
    Full,
    /// Eq. 6.33 (`cos θ ≈ 1`, `sin θ ≈ θ`); the tank moves horizontally only (`az = 0`,
    /// `ax = Xg_dd + Lp θdd`); the generalised TLD force is linearised to `Lp (Fx + Fz θ)`, so the
    /// liquid's weight still acts as restoring force as in eq. 6.6 (documented choice: thesis §6.5
    /// neglects only the vertical motion).
    SmallAngle,
}

/// Base-excited pendulum TMD carrying a TLD (thesis §6.2.1, eq. 6.1–6.9):
///
/// `θdd = −(Xg_dd/Lp) cos θ + Lp (Fx cos θ + Fz sin θ)/(m Lp²) − 2 ζ ω θd cos θ − ω² sin θ`,
/// `ω² = g/Lp`, `ζ = c/(2 m ω)` (eq. 6.7); tank position `X = Lp sin θ`, `Z = Lp (1 − cos θ)` (eq. 6.8),
/// TLD inputs `ax = Xg_dd + θdd Lp cos θ − θd² Lp sin θ`, `az = θdd Lp sin θ + θd² Lp cos θ` (eq. 6.9).
///
/// `m` is the pendulum mass **without the liquid**: the liquid acts only through `Fx`, `Fz`
/// (including its weight `Fz ≈ −m_w g`), so a rigid liquid adds exactly its mass to `m`.
pub struct PendulumTmd {
    /// Pendulum mass without the liquid, kg.
    pub m: f64,
    /// Pendulum length Lp, m.
    pub lp: f64,
    /// Gravity g, m/s².
    pub g: f64,
    /// Damping ratio ζ_TMD of eq. 6.7.
    pub zeta: f64,
    /// Angle θ, rad.
    pub theta: f64,
    /// Angular velocity θd, rad/s.
    pub thetad: f64,
    /// Equation of motion.
    pub kind: PendulumKind,
    base: Box<dyn BaseMotion>,
}

impl PendulumTmd {
    /// Pendulum of mass `m` (kg), length `lp` (m), damping ratio `zeta`, at rest, fixed base, g = 9.81.
    pub fn new(m: f64, lp: f64, zeta: f64, kind: PendulumKind) -> Self {
        Self {
            m,
            lp,
            g: 9.81,
            zeta,
            theta: 0.0,
            thetad: 0.0,
            kind,
            base: Box::new(Fixed),
        }
    }

    /// Pendulum tuned to `f_hz` (Lp = g/ω², eq. 6.7).
    pub fn tuned(m: f64, f_hz: f64, zeta: f64, kind: PendulumKind) -> Self {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        Self::new(m, 9.81 / (w * w), zeta, kind)
    }

    /// Set the base (shake-table) motion.
    pub fn with_base(mut self, base: impl BaseMotion + 'static) -> Self {
        self.base = Box::new(base);
        self
    }

    /// Set the initial angle and rate.
    pub fn with_state(mut self, theta: f64, thetad: f64) -> Self {
        self.theta = theta;
        self.thetad = thetad;
        self
    }

    /// Natural frequency `sqrt(g/Lp)`, rad/s (eq. 6.7).
    pub fn omega(&self) -> f64 {
        (self.g / self.lp).sqrt()
    }

    /// Mechanical energy without the liquid, relative to the base frame:
    /// `½ m Lp² θd² + m g Lp (1 − cos θ)` (eq. 6.1–6.2 with a fixed base).
    pub fn energy(&self) -> f64 {
        0.5 * self.m * self.lp * self.lp * self.thetad * self.thetad
            + self.m * self.g * self.lp * (1.0 - self.theta.cos())
    }

    /// The base motion.
    pub fn base(&self) -> &dyn BaseMotion {
        self.base.as_ref()
    }

    /// Angular acceleration θdd (eq. 6.6 or 6.33) at `t` for state `(th, thd)` with TLD forces held.
    pub fn theta_dd(&self, t: f64, th: f64, thd: f64, fx: f64, fz: f64) -> f64 {
        let w = self.omega();
        let ag = self.base.acc(t);
        let mlp = self.m * self.lp;
        match self.kind {
            PendulumKind::Full => {
                let (s, c) = th.sin_cos();
                -ag / self.lp * c + (fx * c + fz * s) / mlp
                    - 2.0 * self.zeta * w * thd * c
                    - w * w * s
            }
            PendulumKind::SmallAngle => {
                -ag / self.lp + (fx + fz * th) / mlp - 2.0 * self.zeta * w * thd - w * w * th
            }
        }
    }

    fn kinematics(&self, t: f64, tld: &TldOutput) -> (f64, f64) {
        let thdd = self.theta_dd(t, self.theta, self.thetad, tld.fx, tld.fz);
        let ag = self.base.acc(t);
        let (th, thd, lp) = (self.theta, self.thetad, self.lp);
        match self.kind {
            PendulumKind::Full => {
                let (s, c) = th.sin_cos();
                (
                    ag + thdd * lp * c - thd * thd * lp * s,
                    thdd * lp * s + thd * thd * lp * c,
                )
            }
            PendulumKind::SmallAngle => (ag + thdd * lp, 0.0),
        }
    }
}

impl Structure for PendulumTmd {
    fn step(&mut self, t: f64, dt: f64, tld: &TldOutput) {
        let (fx, fz) = (tld.fx, tld.fz);
        let y = rk_gill_step(
            |tt, y: &[f64; 2]| [y[1], self.theta_dd(tt, y[0], y[1], fx, fz)],
            t,
            &[self.theta, self.thetad],
            dt,
        );
        self.theta = y[0];
        self.thetad = y[1];
    }
    fn tank_acceleration(&self, t: f64, tld: &TldOutput) -> (f64, f64) {
        self.kinematics(t, tld)
    }
    fn sample(&self, t: f64, tld: &TldOutput) -> StructureSample {
        let (ax, az) = self.kinematics(t, tld);
        let (x, xd, z) = match self.kind {
            PendulumKind::Full => {
                let (s, c) = self.theta.sin_cos();
                (self.lp * s, self.lp * c * self.thetad, self.lp * (1.0 - c))
            }
            PendulumKind::SmallAngle => (self.lp * self.theta, self.lp * self.thetad, 0.0),
        };
        StructureSample {
            q: self.theta,
            qd: self.thetad,
            x,
            xd,
            z,
            ax,
            az,
            excitation: self.base.disp(t),
            excitation_acc: self.base.acc(t),
        }
    }
    fn excitation_label(&self) -> &'static str {
        "Xg [m]"
    }
}
