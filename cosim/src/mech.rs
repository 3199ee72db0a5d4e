//! Linear equivalent mechanical model of a rectangular TLD with damping screens (Tait 2008; thesis
//! eq. 2.24, 5.13–5.22, 6.27–6.29; docs/model.md).
//!
//! Modal form (docs/model.md): for horizontal base motion only odd modes n are excited; the
//! relative displacement `X_n` of modal mass `m_n = 8 ρ b L² tanh(k_n h)/(n³π³)` obeys
//! `X_n'' + 2 ζ_n ω_n X_n' + ω_n² X_n = −ẍ_g`, with `k_n = nπ/L`, `ω_n² = g k_n tanh(k_n h)` (eq. 2.24 for
//! n = 1). Wall wave height `η(L) = Σ Γ_n X_n`, `Γ_n = 4 tanh(k_n h)/(nπ)`, `η(0) = −η(L)`; liquid force
//! on the tank `Fx = −m_w ẍ_g − Σ m_n Ẍ_n` (docs/fmu.md sign convention: a rigid liquid gives
//! `Fx = −m_w ax`). Mode 1 alone is the equivalent mechanical model: `m_eq = m_1`,
//! `k_eq = m_eq ω_1²` (eq. 6.29), damping `ζ_1 = ζ_w + ζ_eq(amplitude)` (eq. 5.19 without the
//! freeboard term).

use crate::excitation::BaseMotion;
use crate::post::integrate;
use crate::rk::rk_gill_step;
use crate::tld::{TldModel, TldOutput};
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;

/// Linear natural frequency of sloshing mode n of a rectangular tank of length `l` and still depth
/// `h` under gravity `g`: `ω_n² = g k_n tanh(k_n h)`, `k_n = nπ/L` (eq. 2.24 for n = 1), rad/s.
pub fn natural_frequency(n: usize, l: f64, h: f64, g: f64) -> f64 {
    let k = n as f64 * PI / l;
    (g * k * (k * h).tanh()).sqrt()
}

/// Rectangular tank with vertical full-depth screens (the FMU's parameters; defaults: thesis T3).
#[derive(Debug, Clone, PartialEq)]
pub struct RectTank {
    /// Length L along the excitation, m.
    pub l: f64,
    /// Breadth b, m.
    pub b: f64,
    /// Still water depth h, m.
    pub h: f64,
    /// Density ρ, kg/m³.
    pub rho: f64,
    /// Gravity g, m/s².
    pub g: f64,
    /// Kinematic viscosity ν, m²/s.
    pub nu: f64,
    /// Screen positions as fractions of L from the left wall.
    pub screens: Vec<f64>,
    /// Screen loss coefficient Cl.
    pub cl: f64,
    /// Include Stokes-layer damping on the side walls (3-D tank) in ζ_w; `false` = 2-D (bottom + end
    /// walls only), the reference data's choice.
    pub side_walls: bool,
}

impl Default for RectTank {
    fn default() -> Self {
        Self::tait_t3()
    }
}

impl RectTank {
    /// The thesis's T3 tank (Table 3.2; the FMU defaults, docs/fmu.md): L = b = 0.966 m,
    /// h = 0.119 m, screens at 0.4 L and 0.6 L with Cl = 2.16, ρ = 1000, ν = 1e-6, g = 9.81, 2-D
    /// viscous damping.
    pub fn tait_t3() -> Self {
        Self {
            l: 0.966,
            b: 0.966,
            h: 0.119,
            rho: 1000.0,
            g: 9.81,
            nu: 1e-6,
            screens: vec![0.4, 0.6],
            cl: 2.16,
            side_walls: false,
        }
    }

    /// Clean tank (no screens) with the given dimensions.
    pub fn clean(l: f64, b: f64, h: f64) -> Self {
        Self {
            l,
            b,
            h,
            screens: vec![],
            cl: 0.0,
            ..Self::tait_t3()
        }
    }

    /// Total liquid mass `m_w = ρ b L h`, kg.
    pub fn water_mass(&self) -> f64 {
        self.rho * self.b * self.l * self.h
    }

    /// Wavenumber `k_n = nπ/L`, 1/m.
    pub fn k(&self, n: usize) -> f64 {
        n as f64 * PI / self.l
    }

    /// Natural frequency of mode n, `ω_n² = (nπg/L) tanh(nπh/L)` (eq. 2.24), rad/s.
    pub fn omega(&self, n: usize) -> f64 {
        natural_frequency(n, self.l, self.h, self.g)
    }

    /// Modal (sloshing) mass of odd mode n, `m_n = 8 ρ b L² tanh(k_n h)/(n³π³)` (eq. 6.29 for n = 1); 0
    /// for even n (not excited by horizontal motion).
    pub fn modal_mass(&self, n: usize) -> f64 {
        if n.is_multiple_of(2) {
            return 0.0;
        }
        8.0 * self.rho * self.b * self.l * self.l * (self.k(n) * self.h).tanh()
            / (n as f64 * PI).powi(3)
    }

    /// Equivalent TLD mass `m_eq = 8 ρ b L² tanh(πh/L)/π³` (eq. 6.29), kg.
    pub fn m_eq(&self) -> f64 {
        self.modal_mass(1)
    }

    /// Equivalent TLD stiffness `k_eq = m_eq ω_1² = 8 ρ b L g tanh²(πh/L)/π²` (eq. 6.29), N/m.
    pub fn k_eq(&self) -> f64 {
        self.m_eq() * self.omega(1).powi(2)
    }

    /// Wave-height participation `Γ_n = 4 tanh(k_n h)/(nπ)`: `η(L) = Σ Γ_n X_n` (docs/model.md;
    /// the modal participation factor of eq. 5.14/5.22 for n = 1).
    pub fn participation(&self, n: usize) -> f64 {
        4.0 * (self.k(n) * self.h).tanh() / (n as f64 * PI)
    }

    /// Viscous (Stokes boundary-layer) damping ratio of mode n (docs/model.md):
    /// `ζ_w = sqrt(ν/(2ω_n)) [k/sinh(2kh) + (1/L)(1 − 2kh/sinh(2kh)) + 1/b]`, the `1/b` side-wall term
    /// only with [`RectTank::side_walls`]. Tait tank, 2-D: ζ_w,1 = 0.0015.
    pub fn zeta_w(&self, n: usize) -> f64 {
        let k = self.k(n);
        let s = (2.0 * k * self.h).sinh();
        let side = if self.side_walls { 1.0 / self.b } else { 0.0 };
        (self.nu / (2.0 * self.omega(n))).sqrt()
            * (k / s + (1.0 - 2.0 * k * self.h / s) / self.l + side)
    }

    /// Screen damping per unit mode-1 displacement amplitude, `ζ_eq = K X` with
    /// `K = (16/(9π²)) (Cl/L) [tanh²(πh/L) + 3 sech²(πh/L)] Σ_s |sin(π x_s/L)|³`, 1/m
    /// (docs/model.md, energy equivalence of the quadratic screen loss ½ ρ Cl |u| u).
    pub fn screen_coefficient(&self) -> f64 {
        let kh = PI * self.h / self.l;
        let sum: f64 = self
            .screens
            .iter()
            .map(|x| (PI * x).sin().abs().powi(3))
            .sum();
        16.0 / (9.0 * PI * PI) * self.cl / self.l
            * (kh.tanh().powi(2) + 3.0 / kh.cosh().powi(2))
            * sum
    }

    /// Amplitude-dependent equivalent screen damping for sinusoidal response of mode-1 amplitude
    /// `x_amp` (m): `ζ_eq = K x_amp` (Tait 2008; docs/model.md). Tait tank: 3.889 a/L with
    /// the wall amplitude a = Γ_1 X.
    pub fn zeta_eq_sin(&self, x_amp: f64) -> f64 {
        self.screen_coefficient() * x_amp
    }

    /// Equivalent screen damping for Gaussian random response with RMS mode-1 displacement `sigma_x`
    /// (statistical linearisation, docs/model.md): `ζ_eq,r = (3/8) sqrt(8π) K σ_X ≈ 1.880 K σ_X`.
    pub fn zeta_eq_random(&self, sigma_x: f64) -> f64 {
        0.375 * (8.0 * PI).sqrt() * self.screen_coefficient() * sigma_x
    }

    /// Quadratic damping coefficient `c_nl` (kg/m) of the mode-1 screen force `c_nl |Ẋ| Ẋ`, energy-
    /// equivalent to [`RectTank::zeta_eq_sin`]: per cycle `(8/3) c_nl ω² X³ = 2π ζ m_eq ω² X²`, so
    /// `c_nl = (3π/4) m_eq K`.
    pub fn screen_quadratic_coefficient(&self) -> f64 {
        0.75 * PI * self.m_eq() * self.screen_coefficient()
    }

    /// Steady-state response to base motion `x_g = A sin(Ω t)` with `n_modes` odd modes (1 = the
    /// equivalent mechanical model), viscous damping ζ_w on every mode and, if `screens`, the
    /// amplitude-dependent ζ_eq on mode 1, solved for the amplitude by bisection (the "amplitude
    /// iteration"; the fixed point is unique because the response decreases with damping).
    pub fn frequency_response(
        &self,
        a: f64,
        omega: f64,
        n_modes: usize,
        screens: bool,
    ) -> FreqPoint {
        let resp = |n: usize, zeta: f64| {
            let w = self.omega(n);
            Complex64::new(a * omega * omega, 0.0)
                / Complex64::new(w * w - omega * omega, 2.0 * zeta * w * omega)
        };
        let zw1 = self.zeta_w(1);
        let mut zeta1 = zw1;
        if screens && !self.screens.is_empty() && self.cl > 0.0 {
            let x = self_consistent_amplitude(|x| resp(1, zw1 + self.zeta_eq_sin(x)).norm());
            zeta1 = zw1 + self.zeta_eq_sin(x);
        }
        let mut eta = Complex64::new(0.0, 0.0);
        let mut slosh = Complex64::new(0.0, 0.0);
        let mut x1 = Complex64::new(0.0, 0.0);
        for i in 0..n_modes.max(1) {
            let n = 2 * i + 1;
            let z = if n == 1 { zeta1 } else { self.zeta_w(n) };
            let xn = resp(n, z);
            if n == 1 {
                x1 = xn;
            }
            eta += xn * self.participation(n);
            slosh += xn * (self.modal_mass(n) * omega * omega);
        }
        let rigid = Complex64::new(self.water_mass() * a * omega * omega, 0.0);
        FreqPoint {
            omega,
            a,
            x1,
            eta_wall: eta,
            force: rigid + slosh,
            sloshing: slosh,
            zeta1,
            m_w: self.water_mass(),
        }
    }

    /// Frequency response over frequency ratios `betas` (Ω = β ω_1) at base amplitude `a`.
    pub fn sweep(&self, a: f64, betas: &[f64], n_modes: usize, screens: bool) -> Vec<FreqPoint> {
        let w1 = self.omega(1);
        betas
            .iter()
            .map(|b| self.frequency_response(a, b * w1, n_modes, screens))
            .collect()
    }
}

/// One point of the steady-state frequency response to `x_g = A sin(Ω t)` (phasor convention
/// `y(t) = Im(Y e^{iΩt})`, so the base phasor is the real `A` and a phase lag is `−arg Y`).
#[derive(Debug, Clone, Copy)]
pub struct FreqPoint {
    /// Excitation circular frequency Ω, rad/s.
    pub omega: f64,
    /// Base displacement amplitude A (= X0), m.
    pub a: f64,
    /// Mode-1 relative displacement phasor X_1, m.
    pub x1: Complex64,
    /// Wave height at the wall x = L, m (at x = 0 it is the negative).
    pub eta_wall: Complex64,
    /// Force of the liquid on the tank Fx, N (coefficient of the same sine as x_g).
    pub force: Complex64,
    /// Sloshing force = Fx + m_w ẍ_g (water force minus the rigid-liquid inertia, eq. 2.27), N.
    pub sloshing: Complex64,
    /// Converged mode-1 damping ratio ζ_w + ζ_eq.
    pub zeta1: f64,
    /// Liquid mass, kg.
    pub m_w: f64,
}

impl FreqPoint {
    /// |η_wall| / A.
    pub fn eta_over_a(&self) -> f64 {
        self.eta_wall.norm() / self.a
    }
    /// Normalised water force |Fx| / (m_w Ω² A) (eq. 2.27).
    pub fn force_norm(&self) -> f64 {
        self.force.norm() / (self.m_w * self.omega * self.omega * self.a)
    }
    /// Normalised sloshing force |F_s| / (m_w Ω² A) (eq. 2.27).
    pub fn sloshing_norm(&self) -> f64 {
        self.sloshing.norm() / (self.m_w * self.omega * self.omega * self.a)
    }
    /// Phase lag of a phasor w.r.t. x_g in degrees, in [0, 360).
    pub fn lag_deg(z: Complex64) -> f64 {
        (-z.arg().to_degrees()).rem_euclid(360.0)
    }
}

/// Linear 2-DOF structure–TLD model for force excitation (thesis eq. 5.13–5.22, Tait 2008):
/// `(Ms + m_w) Ẍ + m_eq ẍ_r + Cs Ẋ + Ks X = F`, `m_eq (Ẍ + ẍ_r) + c_eq ẋ_r + k_eq x_r = 0`
/// (equivalently `M's = Ms + m_w − m_eq` as in eq. 5.13). `n_tanks` identical tanks act in parallel.
#[derive(Debug, Clone)]
pub struct StructureTld {
    /// Structure generalised mass (without liquid), kg.
    pub ms: f64,
    /// Structure damping, N s/m.
    pub cs: f64,
    /// Structure stiffness, N/m.
    pub ks: f64,
    /// Tank.
    pub tank: RectTank,
    /// Number of identical tanks.
    pub n_tanks: f64,
}

/// Random-response summary of [`StructureTld::random_response`].
#[derive(Debug, Clone, Copy)]
pub struct RandomResponse {
    /// RMS structure displacement σ_X, m (eq. 5.20).
    pub sigma_x: f64,
    /// RMS structure acceleration, m/s².
    pub sigma_a: f64,
    /// RMS equivalent TLD displacement σ_xr, m (eq. 5.21).
    pub sigma_xr: f64,
    /// RMS wall wave height `Γ_1 σ_xr`, m (eq. 5.22).
    pub sigma_eta: f64,
    /// Converged TLD damping ζ_TLD = ζ_w + ζ_eq,random (eq. 5.19 without ζ_FB).
    pub zeta_tld: f64,
}

impl StructureTld {
    /// The thesis's 'Random' structure (Table 3.1: Ms = 4480 kg, Cs = 31 N s/m, Ks = 55 100 N/m)
    /// with one T3 tank ([`RectTank::tait_t3`], Table 3.2).
    pub fn thesis_random_t3() -> Self {
        let s = crate::structure::Sdof::thesis_random();
        Self {
            ms: s.ms,
            cs: s.cs,
            ks: s.ks,
            tank: RectTank::tait_t3(),
            n_tanks: 1.0,
        }
    }

    /// Complex FRFs `(H_s, H_r)` per unit force (m/N) at ω with TLD damping ratio `zeta_tld`.
    pub fn frf(&self, omega: f64, zeta_tld: f64) -> (Complex64, Complex64) {
        let me = self.tank.m_eq() * self.n_tanks;
        let mw = self.tank.water_mass() * self.n_tanks;
        let w1 = self.tank.omega(1);
        let ke = me * w1 * w1;
        let ce = 2.0 * zeta_tld * me * w1;
        let w2 = omega * omega;
        let a11 = Complex64::new(self.ks - w2 * (self.ms + mw), omega * self.cs);
        let a12 = Complex64::new(-w2 * me, 0.0);
        let a22 = Complex64::new(ke - w2 * me, omega * ce);
        let det = a11 * a22 - a12 * a12;
        (a22 / det, -a12 / det)
    }

    /// RMS response to a flat one-sided force PSD `s0` (N²/Hz) on `[f_lo, f_hi]`, with the random
    /// equivalent screen damping iterated on σ_xr (docs/model.md; bisection).
    pub fn random_response(&self, s0: f64, f_lo: f64, f_hi: f64) -> RandomResponse {
        let zw = self.tank.zeta_w(1);
        let var = |z: f64| {
            let hs = |f: f64| self.frf(2.0 * PI * f, z).0.norm_sqr();
            let hr = |f: f64| self.frf(2.0 * PI * f, z).1.norm_sqr();
            let ha = |f: f64| (2.0 * PI * f).powi(4) * self.frf(2.0 * PI * f, z).0.norm_sqr();
            (
                s0 * integrate(&hs, f_lo, f_hi, 1e-8),
                s0 * integrate(&hr, f_lo, f_hi, 1e-8),
                s0 * integrate(&ha, f_lo, f_hi, 1e-8),
            )
        };
        let has_screens = !self.tank.screens.is_empty() && self.tank.cl > 0.0;
        let mut zeta = zw;
        if has_screens {
            let r = |s: f64| var(zw + self.tank.zeta_eq_random(s)).1.sqrt();
            let (mut lo, mut hi) = (0.0, r(0.0));
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if mid - r(mid) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            zeta = zw + self.tank.zeta_eq_random(0.5 * (lo + hi));
        }
        let (vx, vr, va) = var(zeta);
        RandomResponse {
            sigma_x: vx.sqrt(),
            sigma_a: va.sqrt(),
            sigma_xr: vr.sqrt(),
            sigma_eta: self.tank.participation(1) * vr.sqrt(),
            zeta_tld: zeta,
        }
    }
}

impl StructureTld {
    /// RMS response to a flat force PSD with a fixed TLD damping ratio `zeta_tld` (no iteration).
    pub fn random_response_fixed(
        &self,
        s0: f64,
        f_lo: f64,
        f_hi: f64,
        zeta_tld: f64,
    ) -> RandomResponse {
        let hs = |f: f64| self.frf(2.0 * PI * f, zeta_tld).0.norm_sqr();
        let hr = |f: f64| self.frf(2.0 * PI * f, zeta_tld).1.norm_sqr();
        let ha = |f: f64| (2.0 * PI * f).powi(4) * self.frf(2.0 * PI * f, zeta_tld).0.norm_sqr();
        let vx = s0 * integrate(&hs, f_lo, f_hi, 1e-8);
        let vr = s0 * integrate(&hr, f_lo, f_hi, 1e-8);
        let va = s0 * integrate(&ha, f_lo, f_hi, 1e-8);
        RandomResponse {
            sigma_x: vx.sqrt(),
            sigma_a: va.sqrt(),
            sigma_xr: vr.sqrt(),
            sigma_eta: self.tank.participation(1) * vr.sqrt(),
            zeta_tld,
        }
    }

    /// Squared MAF of the structure with TLD, `|Ks H_s(ω)|²` (eq. 3.17 for the linear model).
    pub fn maf_squared(&self, f_hz: f64, zeta_tld: f64) -> f64 {
        (self.frf(2.0 * PI * f_hz, zeta_tld).0 * self.ks).norm_sqr()
    }
}

/// Linear equivalent mechanical model of the base-excited pendulum TMD–TLD (thesis §6.2.4,
/// eq. 6.27–6.29; small-angle, mode 1):
/// `(m + m_w) Ẍ_T + m_eq ẍ_r + c_T Ẋ_T + (m + m_w)(g/Lp) X_T = −(m + m_w) ẍ_g`,
/// `m_eq (Ẍ_T + ẍ_r) + c_eq ẋ_r + k_eq x_r = −m_eq ẍ_g`,
/// with `X_T` the TMD displacement relative to the base, `x_r` the equivalent TLD displacement
/// relative to the tank, `c_T = 2 ζ_TMD ω_TMD m` (eq. 6.7, m without the liquid as in
/// [`crate::structure::PendulumTmd`]; the liquid's weight adds the stiffness `m_w g/Lp`, eq. 6.28),
/// `c_eq = 2 (ζ_w + ζ_eq(|x_r|)) m_eq ω_1`.
#[derive(Debug, Clone)]
pub struct PendulumTld {
    /// Pendulum mass without the liquid, kg.
    pub m: f64,
    /// Pendulum length, m.
    pub lp: f64,
    /// TMD damping ratio (eq. 6.7).
    pub zeta: f64,
    /// Tank (with screens).
    pub tank: RectTank,
}

/// One frequency point of [`PendulumTld::response`] (phasors w.r.t. `x_g = A sin Ωt`).
#[derive(Debug, Clone, Copy)]
pub struct PendulumTldPoint {
    /// Ω, rad/s.
    pub omega: f64,
    /// Base amplitude A, m.
    pub a: f64,
    /// TMD displacement relative to the base, m.
    pub x_tmd: Complex64,
    /// Equivalent TLD displacement relative to the tank, m.
    pub x_r: Complex64,
    /// Wall wave height `Γ_1 x_r`, m.
    pub eta_wall: Complex64,
    /// Horizontal liquid force on the tank Fx, N.
    pub f_tld: Complex64,
    /// Force the base exerts on the TMD–TLD `m a_T − Fx` (eq. 6.30), N.
    pub f_base: Complex64,
    /// Converged TLD damping ratio.
    pub zeta_tld: f64,
    /// Energy dissipated per cycle by TMD–TLD from the base, eq. 6.31: `π |F||A| sin(arg F − arg A)`, J.
    pub energy_tmd_tld: f64,
    /// Energy dissipated per cycle by the TLD from the TMD: `∮ (−Fx) dX_abs`, J.
    pub energy_tld: f64,
}

impl PendulumTld {
    /// Steady response at Ω to `x_g = A sin Ωt` with the amplitude-dependent screen damping iterated
    /// (bisection on |x_r|).
    pub fn response(&self, a: f64, omega: f64) -> PendulumTldPoint {
        let t = &self.tank;
        let (mw, me) = (t.water_mass(), t.m_eq());
        let w1 = t.omega(1);
        let ke = me * w1 * w1;
        let mt = self.m + mw;
        let wt = (t.g / self.lp).sqrt();
        let ct = 2.0 * self.zeta * wt * self.m;
        let kt = mt * t.g / self.lp;
        let w2 = omega * omega;
        let solve = |z: f64| {
            let ce = 2.0 * z * me * w1;
            let a11 = Complex64::new(kt - w2 * mt, omega * ct);
            let a12 = Complex64::new(-w2 * me, 0.0);
            let a22 = Complex64::new(ke - w2 * me, omega * ce);
            // x_g'' = -w2 A  ->  rhs = [mt, me] w2 A
            let (r1, r2) = (
                Complex64::new(mt * w2 * a, 0.0),
                Complex64::new(me * w2 * a, 0.0),
            );
            let det = a11 * a22 - a12 * a12;
            ((r1 * a22 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det)
        };
        let zw = t.zeta_w(1);
        let mut z = zw;
        if !t.screens.is_empty() && t.cl > 0.0 {
            let x = self_consistent_amplitude(|x| solve(zw + t.zeta_eq_sin(x)).1.norm());
            z = zw + t.zeta_eq_sin(x);
        }
        let (xt, xr) = solve(z);
        let ag = Complex64::new(-w2 * a, 0.0);
        let a_tank = ag - xt * w2;
        let a_r = -xr * w2;
        let f_tld = -(a_tank * mw) - a_r * me;
        let f_base = a_tank * self.m - f_tld;
        let xg = Complex64::new(a, 0.0);
        let work =
            |f: Complex64, x: Complex64| PI * f.norm() * x.norm() * (f.arg() - x.arg()).sin();
        PendulumTldPoint {
            omega,
            a,
            x_tmd: xt,
            x_r: xr,
            eta_wall: xr * t.participation(1),
            f_tld,
            f_base,
            zeta_tld: z,
            energy_tmd_tld: work(f_base, xg),
            energy_tld: work(-f_tld, xg + xt),
        }
    }
}

/// Screen damping in the time-domain model [`MechanicalTld`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScreenDamping {
    /// No screen damping (viscous ζ_w only).
    None,
    /// Nonlinear quadratic screen force `c_nl |Ẋ_1| Ẋ_1` on mode 1
    /// ([`RectTank::screen_quadratic_coefficient`]).
    Quadratic,
    /// Fixed additional linear damping ratio on mode 1 (e.g. ζ_eq from an amplitude estimate).
    EquivalentLinear(f64),
}

/// Time-domain linear (multi-)modal TLD implementing [`TldModel`] (docs/model.md):
/// per odd mode `Ẍ_n = −ax − 2ζ_nω_nẊ_n − ω_n² (1 + az/g) X_n` (mode 1 plus the screen term), the
/// vertical acceleration modulating gravity; outputs `Fx = −m_w ax − Σ m_n Ẍ_n`,
/// `Fz = −m_w (g + az)`, `η(x) = −Σ Γ_n X_n cos(k_n x)` at 0.05 L, 0.5 L, 0.95 L (held `ax > 0` gives
/// `η_left > 0`, docs/fmu.md). Each step is split into RK–Gill substeps of at most `max_substep`.
#[derive(Debug, Clone)]
pub struct MechanicalTld {
    /// Tank and screens.
    pub tank: RectTank,
    /// Screen damping form.
    pub screen: ScreenDamping,
    /// Largest internal RK–Gill step, s (default: 1/40 of the highest mode's period).
    pub max_substep: f64,
    modes: Vec<ModeData>,
    state: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy)]
struct ModeData {
    n: usize,
    omega: f64,
    mass: f64,
    gamma: f64,
    zeta: f64,
    k: f64,
}

impl MechanicalTld {
    /// `n_modes` odd modes (1 = equivalent mechanical model) with the given screen damping.
    pub fn new(tank: RectTank, n_modes: usize, screen: ScreenDamping) -> Self {
        let modes: Vec<ModeData> = (0..n_modes.max(1))
            .map(|i| {
                let n = 2 * i + 1;
                ModeData {
                    n,
                    omega: tank.omega(n),
                    mass: tank.modal_mass(n),
                    gamma: tank.participation(n),
                    zeta: tank.zeta_w(n),
                    k: tank.k(n),
                }
            })
            .collect();
        let wmax = modes.iter().map(|m| m.omega).fold(0.0, f64::max);
        let max_substep = 2.0 * PI / wmax / 40.0;
        let state = vec![[0.0; 2]; modes.len()];
        Self {
            tank,
            screen,
            max_substep,
            modes,
            state,
        }
    }

    /// Mode-n relative displacements and velocities `(X_n, Ẋ_n)` (n = 1, 3, 5 …).
    pub fn modal_state(&self) -> &[[f64; 2]] {
        &self.state
    }

    fn accel(&self, i: usize, x: f64, v: f64, ax: f64, az: f64) -> f64 {
        let m = &self.modes[i];
        let mut a =
            -ax - 2.0 * m.zeta * m.omega * v - m.omega * m.omega * (1.0 + az / self.tank.g) * x;
        if m.n == 1 {
            match self.screen {
                ScreenDamping::None => {}
                ScreenDamping::Quadratic => {
                    a -= self.tank.screen_quadratic_coefficient() / m.mass * v.abs() * v;
                }
                ScreenDamping::EquivalentLinear(z) => a -= 2.0 * z * m.omega * v,
            }
        }
        a
    }

    fn output(&self, ax: f64, az: f64) -> TldOutput {
        let mut fx = -self.tank.water_mass() * ax;
        let mut eta = [0.0; 3];
        let xs = [0.05 * self.tank.l, 0.5 * self.tank.l, 0.95 * self.tank.l];
        for (i, m) in self.modes.iter().enumerate() {
            let [x, v] = self.state[i];
            fx -= m.mass * self.accel(i, x, v, ax, az);
            for (e, xp) in eta.iter_mut().zip(xs) {
                *e -= m.gamma * x * (m.k * xp).cos();
            }
        }
        TldOutput {
            fx,
            fz: -self.tank.water_mass() * (self.tank.g + az),
            eta,
        }
    }
}

impl TldModel for MechanicalTld {
    fn step(&mut self, dt: f64, ax: f64, az: f64) -> Result<TldOutput, String> {
        if !(ax.is_finite() && az.is_finite() && dt > 0.0) {
            return Err(format!(
                "MechanicalTld: bad input dt = {dt}, ax = {ax}, az = {az}"
            ));
        }
        let n = (dt / self.max_substep).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for i in 0..self.modes.len() {
            let mut y = self.state[i];
            for _ in 0..n {
                y = rk_gill_step(
                    |_, y: &[f64; 2]| [y[1], self.accel(i, y[0], y[1], ax, az)],
                    0.0,
                    &y,
                    h,
                );
            }
            self.state[i] = y;
        }
        let out = self.output(ax, az);
        if !out.fx.is_finite() {
            return Err("MechanicalTld: non-finite force".into());
        }
        Ok(out)
    }
    fn initial_output(&mut self) -> Result<TldOutput, String> {
        Ok(self.output(0.0, 0.0))
    }
}

/// Record of [`shake_table`]: times, TLD outputs and the applied accelerations.
#[derive(Debug, Clone, Default)]
pub struct ShakeTableRecord {
    /// Time, s.
    pub t: Vec<f64>,
    /// TLD outputs at `t`.
    pub out: Vec<TldOutput>,
    /// Applied base acceleration at `t`, m/s².
    pub ax: Vec<f64>,
}

/// Drive a [`TldModel`] directly with a base motion (a shake-table sweep point, thesis §2.4): step
/// with `ax = Xg_dd(t_{n+1})` held, `az = 0`, sampled every step.
pub fn shake_table(
    tld: &mut dyn TldModel,
    base: &dyn BaseMotion,
    dt: f64,
    duration: f64,
) -> Result<ShakeTableRecord, String> {
    let n = (duration / dt).round() as usize;
    let mut r = ShakeTableRecord::default();
    r.t.push(0.0);
    r.out.push(tld.initial_output()?);
    r.ax.push(base.acc(0.0));
    for i in 1..=n {
        let ti = i as f64 * dt;
        let a = base.acc(ti);
        r.out.push(tld.step(dt, a, 0.0)?);
        r.t.push(ti);
        r.ax.push(a);
    }
    Ok(r)
}

/// The amplitude iteration of the equivalent-linear screen damping: the amplitude x with
/// `x = response(x)`, where `response` falls as the amplitude-dependent damping rises; bisection
/// on [0, response(0)] to relative 1e-14.
fn self_consistent_amplitude(response: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.0, response(0.0));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid - response(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= 1e-14 * hi.max(1e-300) {
            break;
        }
    }
    0.5 * (lo + hi)
}
