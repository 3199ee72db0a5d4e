//! Wave-height probes (docs/model.md#d14-wave-height-probes): the free-surface height at a
//! position from the particle positions, and the still level that zeroes them; evaluated only
//! when asked for.
//!
//! A real wave gauge is zeroed at still water. The discrete surface of a particle model at rest is
//! not exactly the nominal depth h: the kernel-summation surface of an equilibrium arrangement
//! sits a fraction of a particle spacing below h, a little lower still within one kernel support
//! of a side wall. A [`StillLevel`] holds the equilibrium arrangement of the scene (the start
//! arrangement, at rest) and measures that level, so that `eta = z_surface(x, t) −
//! z_surface(x, rest)`: every probe reads 0 at rest, and a held tilt is measured from the still
//! surface, not from h.

use crate::kernel::Wendland;

/// Height (m) of the free surface above the tank floor at x = xp: the highest z where
/// `sum_j m W(xp, z) >= 0.5 rho0`, linearly interpolated; `None` when no particle is within one
/// kernel support of xp (a dry column).
///
/// The density is sampled downwards on a grid of 0.05 h from one kernel support above the
/// highest particle of the probe's column; each sample sums only over the column's particles
/// within one support in z (the column is sorted by height once), so a probe costs about a
/// quarter of the kernel evaluations of summing the whole column at every sample.
pub(crate) fn surface_height(
    x: &[f64],
    z: &[f64],
    xp: f64,
    kernel: &Wendland,
    m: f64,
    rho0: f64,
) -> Option<f64> {
    let reach = kernel.support();
    // the particles of the probe's column, highest first
    let mut column: Vec<(f64, f64)> = x
        .iter()
        .zip(z)
        .filter(|(&x, _)| (x - xp).abs() < reach)
        .map(|(&x, &z)| (x - xp, z))
        .collect();
    if column.is_empty() {
        return None;
    }
    column.sort_by(|a, b| b.1.total_cmp(&a.1));
    let ztop = column[0].1;
    // [first, last) = the column's particles with |z - zq| < reach, zq decreasing
    let (mut first, mut last) = (0, 0);
    let mut density = |zq: f64| -> f64 {
        while first < column.len() && column[first].1 >= zq + reach {
            first += 1;
        }
        while last < column.len() && column[last].1 > zq - reach {
            last += 1;
        }
        // first <= last: a particle at or above zq + reach is also above zq - reach
        let s: f64 = column[first..last]
            .iter()
            .map(|&(dx, z)| kernel.w((dx * dx + (z - zq) * (z - zq)).sqrt()))
            .sum();
        s * m
    };
    let target = 0.5 * rho0;
    let step = 0.05 * kernel.h;
    let mut zq = ztop + reach;
    let mut prev = density(zq);
    while zq > -reach {
        let znext = zq - step;
        let d = density(znext);
        if d >= target {
            let frac = (target - d) / (prev - d);
            return Some(znext + frac * step);
        }
        prev = d;
        zq = znext;
    }
    None
}

/// The still level of a scene: its equilibrium arrangement at rest and the surface heights that
/// zero the probes.
#[derive(Clone, Debug)]
pub(crate) struct StillLevel {
    x: Vec<f64>,
    z: Vec<f64>,
    /// Still surface height (m above the floor) at each scene probe.
    at_probes: Vec<f64>,
}

impl StillLevel {
    /// No still level yet (every height 0), until the start arrangement is known.
    pub fn empty() -> Self {
        StillLevel {
            x: Vec::new(),
            z: Vec::new(),
            at_probes: Vec::new(),
        }
    }

    /// The still level of the arrangement (x, z) at rest, with the heights at `probes` (m)
    /// measured once.
    pub fn new(x: &[f64], z: &[f64], probes: &[f64], kernel: &Wendland, m: f64, rho0: f64) -> Self {
        let mut s = StillLevel {
            x: x.to_vec(),
            z: z.to_vec(),
            at_probes: Vec::new(),
        };
        s.at_probes = probes
            .iter()
            .map(|&xp| s.height_at(xp, kernel, m, rho0))
            .collect();
        s
    }

    /// Still surface height (m above the floor) at x = xp; 0 where the still liquid does not
    /// reach (beyond a dam-break column).
    pub fn height_at(&self, xp: f64, kernel: &Wendland, m: f64, rho0: f64) -> f64 {
        surface_height(&self.x, &self.z, xp, kernel, m, rho0).unwrap_or(0.0)
    }

    /// Still surface height at scene probe k (m above the floor).
    pub fn at_probe(&self, k: usize) -> f64 {
        self.at_probes[k]
    }
}
