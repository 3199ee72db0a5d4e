//! Evaluation of the excitation [`Signal`]s of a scene (standalone runs, `tld run`).

use crate::scene::Signal;
use std::f64::consts::PI;

/// A signal ready to evaluate: CSV tables are loaded once.
#[derive(Clone, Debug)]
pub enum SignalFn {
    /// Zero.
    Zero,
    /// a(t) = amplitude sin(w t).
    Sine {
        /// Amplitude (m/s2).
        amplitude: f64,
        /// Angular frequency (rad/s).
        omega: f64,
    },
    /// Half-sine pulse.
    Pulse {
        /// Peak (m/s2).
        amplitude: f64,
        /// Duration (s).
        duration: f64,
    },
    /// Linear interpolation in a (t, a) table, zero outside it.
    Table(Vec<(f64, f64)>),
}

impl SignalFn {
    /// Prepare a scene signal (reads a CSV table from disk).
    pub fn new(sig: &Signal) -> Result<SignalFn, String> {
        Ok(match sig {
            Signal::Zero => SignalFn::Zero,
            Signal::SineAcceleration {
                amplitude,
                frequency,
            } => SignalFn::Sine {
                amplitude: *amplitude,
                omega: 2.0 * PI * frequency,
            },
            Signal::SineDisplacement { x0, frequency } => {
                let w = 2.0 * PI * frequency;
                SignalFn::Sine {
                    amplitude: -x0 * w * w,
                    omega: w,
                }
            }
            Signal::Pulse {
                amplitude,
                duration,
            } => SignalFn::Pulse {
                amplitude: *amplitude,
                duration: *duration,
            },
            Signal::Csv { path } => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| format!("cannot read signal table {path}: {e}"))?;
                let mut rows = Vec::new();
                for (ln, line) in text.lines().enumerate() {
                    let cols: Vec<&str> = line.split(',').map(str::trim).collect();
                    if cols.len() < 2 {
                        continue;
                    }
                    match (cols[0].parse::<f64>(), cols[1].parse::<f64>()) {
                        (Ok(t), Ok(a)) if t.is_finite() && a.is_finite() => rows.push((t, a)),
                        (Ok(_), Ok(_)) => {
                            return Err(format!("{path}:{}: non-finite value", ln + 1))
                        }
                        _ => continue,
                    }
                }
                if rows.len() < 2 || rows.windows(2).any(|w| w[1].0 <= w[0].0) {
                    return Err(format!(
                        "{path}: need >= 2 rows (t, a) with strictly increasing t"
                    ));
                }
                SignalFn::Table(rows)
            }
        })
    }

    /// Value at time t.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            SignalFn::Zero => 0.0,
            SignalFn::Sine { amplitude, omega } => amplitude * (omega * t).sin(),
            SignalFn::Pulse {
                amplitude,
                duration,
            } => {
                if t >= 0.0 && t <= *duration {
                    amplitude * (PI * t / duration).sin()
                } else {
                    0.0
                }
            }
            SignalFn::Table(rows) => {
                if t < rows[0].0 || t > rows[rows.len() - 1].0 {
                    return 0.0;
                }
                let k = rows.partition_point(|r| r.0 <= t).clamp(1, rows.len() - 1);
                let (t0, a0) = rows[k - 1];
                let (t1, a1) = rows[k];
                a0 + (a1 - a0) * (t - t0) / (t1 - t0)
            }
        }
    }
}
