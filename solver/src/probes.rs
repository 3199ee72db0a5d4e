//! Wave-height probes (docs/model.md#d14-wave-height-probes): the free-surface elevation at
//! fixed positions along the tank, evaluated only when asked for.

use crate::fluid::FluidState;
use crate::params::Parameters;

/// Free-surface elevation at x = xp (m): the highest z where sum_j m W(xp, z) >= 0.5 rho0,
/// linearly interpolated, minus the still depth h (−h for a dry column).
///
/// The density is sampled downwards on a grid of 0.05 h from one kernel support above the
/// highest particle of the probe's column; each sample sums only over the column's particles
/// within one support in z (the column is sorted by height once), so a probe costs about a
/// quarter of the kernel evaluations of summing the whole column at every sample.
pub(crate) fn elevation_at(fluid: &FluidState, p: &Parameters, xp: f64) -> f64 {
    let k = &p.kernel;
    let reach = k.support();
    // the particles of the probe's column, highest first
    let mut column: Vec<(f64, f64)> = fluid
        .x
        .iter()
        .zip(&fluid.z)
        .filter(|(&x, _)| (x - xp).abs() < reach)
        .map(|(&x, &z)| (x - xp, z))
        .collect();
    if column.is_empty() {
        return -p.still_depth;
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
            .map(|&(dx, z)| k.w((dx * dx + (z - zq) * (z - zq)).sqrt()))
            .sum();
        s * p.particle_mass
    };
    let target = 0.5 * p.rest_density;
    let step = 0.05 * p.smoothing_length;
    let mut zq = ztop + reach;
    let mut prev = density(zq);
    while zq > -reach {
        let znext = zq - step;
        let d = density(znext);
        if d >= target {
            let frac = (target - d) / (prev - d);
            return znext + frac * step - p.still_depth;
        }
        prev = d;
        zq = znext;
    }
    -p.still_depth
}
