//! Serde descriptions of structures and excitations (for `tld cosim SCENE.toml` and examples):
//! build a boxed [`Structure`] from a [`StructureConfig`] plus an [`ExcitationConfig`].
//!
//! TOML example:
//! ```toml
//! [structure]
//! kind = "sdof"
//! ms = 4480.0
//! cs = 31.0
//! ks = 55100.0
//! [excitation]
//! kind = "noise"
//! sigma = 165.0
//! seed = 1
//! ```

use crate::excitation::{BandLimitedNoise, Chirp, Fixed, SineBase, TransientSegment};
use crate::structure::{PendulumKind, PendulumTmd, Sdof, Structure};
use serde::{Deserialize, Serialize};

fn d_f_lo() -> f64 {
    0.2
}
fn d_f_hi() -> f64 {
    1.2
}
fn d_period() -> f64 {
    4096.0
}
fn d_fs() -> f64 {
    50.0
}
fn d_len() -> f64 {
    35.0
}
fn d_g() -> f64 {
    9.81
}

/// Structure model description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StructureConfig {
    /// SDOF `Ms Xdd + Cs Xd + Ks X = F_ext + Fx` (eq. 5.9); excited by a force.
    Sdof {
        /// Generalised mass, kg.
        ms: f64,
        /// Generalised damping, N s/m.
        cs: f64,
        /// Generalised stiffness, N/m.
        ks: f64,
        /// Initial displacement, m.
        #[serde(default)]
        x0: f64,
        /// Initial velocity, m/s.
        #[serde(default)]
        v0: f64,
    },
    /// Pendulum TMD (eq. 6.6 or 6.33); excited by a base motion.
    Pendulum {
        /// Pendulum mass without the liquid, kg.
        m: f64,
        /// Length, m (or give `f_hz`).
        #[serde(default)]
        lp: Option<f64>,
        /// Tuning frequency sqrt(g/Lp)/2π, Hz (used if `lp` is absent).
        #[serde(default)]
        f_hz: Option<f64>,
        /// Damping ratio (eq. 6.7).
        #[serde(default)]
        zeta: f64,
        /// Use the small-angle equation 6.33.
        #[serde(default)]
        small_angle: bool,
        /// Initial angle, rad.
        #[serde(default)]
        theta0: f64,
        /// Gravity, m/s².
        #[serde(default = "d_g")]
        g: f64,
    },
}

/// Excitation description (a force for the SDOF, a base motion for the pendulum).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ExcitationConfig {
    /// None (free vibration).
    None,
    /// Band-limited white-noise force ([`BandLimitedNoise`]).
    Noise {
        /// RMS, N.
        sigma: f64,
        /// Seed.
        #[serde(default)]
        seed: u64,
        /// Lower band edge, Hz.
        #[serde(default = "d_f_lo")]
        f_lo: f64,
        /// Upper band edge, Hz.
        #[serde(default = "d_f_hi")]
        f_hi: f64,
        /// Repeat period, s.
        #[serde(default = "d_period")]
        period: f64,
        /// Grid sample rate, Hz.
        #[serde(default = "d_fs")]
        fs: f64,
    },
    /// Transient force: a segment of the noise scaled to peak `f0` ([`TransientSegment`]).
    Transient {
        /// Peak force, N.
        f0: f64,
        /// Start of the segment in the source noise, s.
        #[serde(default)]
        t_start: f64,
        /// Segment length, s.
        #[serde(default = "d_len")]
        length: f64,
        /// Seed of the source noise.
        #[serde(default)]
        seed: u64,
    },
    /// Sinusoidal base displacement ([`SineBase`]).
    Sine {
        /// Amplitude, m.
        x0: f64,
        /// Frequency, Hz.
        f_hz: f64,
        /// Half-cosine ramp length in cycles (0 = none).
        #[serde(default)]
        ramp_cycles: f64,
    },
    /// Linear chirp base displacement ([`Chirp`]).
    Chirp {
        /// Amplitude, m.
        x0: f64,
        /// Start frequency, Hz.
        f0: f64,
        /// End frequency, Hz.
        f1: f64,
        /// Sweep duration, s.
        duration: f64,
    },
}

impl ExcitationConfig {
    /// The band-limited noise force of a `noise` excitation, `None` for the other kinds.
    pub fn noise(&self) -> Option<BandLimitedNoise> {
        match self {
            ExcitationConfig::Noise {
                sigma,
                seed,
                f_lo,
                f_hi,
                period,
                fs,
            } => Some(BandLimitedNoise::new(
                *f_lo, *f_hi, *sigma, *period, *fs, *seed,
            )),
            _ => None,
        }
    }
}

/// Build the structure with its excitation. Errors name the offending field.
pub fn build_structure(
    s: &StructureConfig,
    e: &ExcitationConfig,
) -> Result<Box<dyn Structure>, String> {
    match s {
        StructureConfig::Sdof { ms, cs, ks, x0, v0 } => {
            if !(*ms > 0.0 && *ks > 0.0 && *cs >= 0.0) {
                return Err("structure: need ms > 0, ks > 0, cs >= 0".into());
            }
            let sd = Sdof::new(*ms, *cs, *ks).with_state(*x0, *v0);
            Ok(match e {
                ExcitationConfig::None => Box::new(sd),
                ExcitationConfig::Noise { .. } => {
                    Box::new(sd.with_force(e.noise().expect("noise config")))
                }
                ExcitationConfig::Transient {
                    f0,
                    t_start,
                    length,
                    seed,
                } => {
                    let src = BandLimitedNoise::new(0.2, 1.2, 1.0, 4096.0, 50.0, *seed);
                    Box::new(sd.with_force(TransientSegment::from_signal(
                        &src, *t_start, *length, *f0, 50.0, 0.0,
                    )))
                }
                _ => {
                    return Err("excitation: an SDOF takes a force (none, noise, transient)".into())
                }
            })
        }
        StructureConfig::Pendulum {
            m,
            lp,
            f_hz,
            zeta,
            small_angle,
            theta0,
            g,
        } => {
            let kind = if *small_angle {
                PendulumKind::SmallAngle
            } else {
                PendulumKind::Full
            };
            let lp = match (lp, f_hz) {
                (Some(l), _) => *l,
                (None, Some(f)) => g / (2.0 * std::f64::consts::PI * f).powi(2),
                _ => return Err("structure: pendulum needs lp or f_hz".into()),
            };
            if !(*m > 0.0 && lp > 0.0) {
                return Err("structure: need m > 0 and lp > 0".into());
            }
            let mut p = PendulumTmd::new(*m, lp, *zeta, kind).with_state(*theta0, 0.0);
            p.g = *g;
            Ok(match e {
                ExcitationConfig::None => Box::new(p.with_base(Fixed)),
                ExcitationConfig::Sine {
                    x0,
                    f_hz,
                    ramp_cycles,
                } => Box::new(p.with_base(SineBase::new(*x0, *f_hz, *ramp_cycles))),
                ExcitationConfig::Chirp {
                    x0,
                    f0,
                    f1,
                    duration,
                } => Box::new(p.with_base(Chirp {
                    x0: *x0,
                    f0: *f0,
                    f1: *f1,
                    duration: *duration,
                })),
                _ => {
                    return Err(
                        "excitation: a pendulum takes a base motion (none, sine, chirp)".into(),
                    )
                }
            })
        }
    }
}
