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

/// The kernel summation a probe reads the surface from: `sum_j m W(r)` against `0.5 rho0`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Summation<'a> {
    /// The kernel W.
    pub kernel: &'a Wendland,
    /// Particle mass m (kg per m of breadth).
    pub m: f64,
    /// Rest density rho0 (kg/m3).
    pub rho0: f64,
}

/// Height (m) of the free surface above the tank floor at x = xp: the highest z where
/// `sum_j m W(xp, z) >= 0.5 rho0`, linearly interpolated; `None` when no particle is within one
/// kernel support of xp (a dry column).
///
/// The density is sampled downwards on a grid of 0.05 h from one kernel support above the
/// highest particle of the probe's column; each sample sums only over the column's particles
/// within one support in z (the column is sorted by height once), so a probe costs about a
/// quarter of the kernel evaluations of summing the whole column at every sample.
pub(crate) fn surface_height(x: &[f64], z: &[f64], xp: f64, sum: Summation) -> Option<f64> {
    surface_heights(x, z, &[xp], sum)[0]
}

/// [`surface_height`] at each of `probes` (m), the columns of all of them gathered in one pass
/// over the particles (the same values as one probe at a time).
pub(crate) fn surface_heights(
    x: &[f64],
    z: &[f64],
    probes: &[f64],
    sum: Summation,
) -> Vec<Option<f64>> {
    let mut out = vec![None; probes.len()];
    Columns::default().surface_heights(x, z, probes, sum, |k, h| out[k] = h);
    out
}

/// One probe column's particle: (x − xp, z, particle index).
type Entry = (f64, f64, u32);

/// The probes' columns, kept between evaluations so that, once they have grown to the columns'
/// size, reading the wave heights allocates nothing.
#[derive(Clone, Debug, Default)]
pub(crate) struct Columns(Vec<Vec<Entry>>);

impl Columns {
    /// [`surface_height`] at each of `probes`, given to `put` with the probe's index, the
    /// columns of all of them gathered in one pass over the particles.
    pub(crate) fn surface_heights(
        &mut self,
        x: &[f64],
        z: &[f64],
        probes: &[f64],
        sum: Summation,
        mut put: impl FnMut(usize, Option<f64>),
    ) {
        let reach = sum.kernel.support();
        self.0.resize_with(probes.len(), Vec::new);
        let columns = &mut self.0[..probes.len()];
        columns.iter_mut().for_each(Vec::clear);
        // the particles of each probe's column, in particle order
        for (i, (&xi, &zi)) in x.iter().zip(z).enumerate() {
            for (column, &xp) in columns.iter_mut().zip(probes) {
                if (xi - xp).abs() < reach {
                    column.push((xi - xp, zi, i as u32));
                }
            }
        }
        for (k, column) in columns.iter_mut().enumerate() {
            put(k, column_surface(column, sum));
        }
    }
}

/// The surface height of one probe's column: its particles as (x − xp, z, index), in particle
/// order (reordered by height here).
fn column_surface(column: &mut [Entry], sum: Summation) -> Option<f64> {
    let Summation { kernel, m, rho0 } = sum;
    let reach = kernel.support();
    if column.is_empty() {
        return None;
    }
    // highest first, equal heights in particle order (the order of a stable sort, without
    // its buffer)
    column.sort_unstable_by(|a, b| b.1.total_cmp(&a.1).then(a.2.cmp(&b.2)));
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
            .map(|&(dx, z, _)| kernel.w((dx * dx + (z - zq) * (z - zq)).sqrt()))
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
    pub fn new(x: &[f64], z: &[f64], probes: &[f64], sum: Summation) -> Self {
        let mut s = StillLevel {
            x: x.to_vec(),
            z: z.to_vec(),
            at_probes: Vec::new(),
        };
        s.at_probes = surface_heights(x, z, probes, sum)
            .into_iter()
            .map(|h| h.unwrap_or(0.0))
            .collect();
        s
    }

    /// Still surface height (m above the floor) at x = xp; 0 where the still liquid does not
    /// reach (beyond a dam-break column).
    pub fn height_at(&self, xp: f64, sum: Summation) -> f64 {
        surface_height(&self.x, &self.z, xp, sum).unwrap_or(0.0)
    }

    /// Still surface height at scene probe k (m above the floor).
    pub fn at_probe(&self, k: usize) -> f64 {
        self.at_probes[k]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The probes gathered in one pass give the same bits as one probe at a time, also at a
    /// dry column and with equal heights in a row.
    #[test]
    fn probes_in_one_pass_equal_one_at_a_time() {
        let (dp, h) = (0.01, 0.013);
        let kernel = Wendland::new(h);
        let (mut x, mut z) = (Vec::new(), Vec::new());
        for i in 0..40 {
            for j in 0..(12 + i % 3) {
                x.push((i as f64 + 0.5) * dp);
                z.push((j as f64 + 0.5) * dp + 1e-4 * ((i * 7 + j) % 5) as f64);
            }
        }
        let (m, rho0) = (1000.0 * dp * dp, 1000.0);
        let probes = [0.0, 0.123, 0.2, 0.39, 0.9];
        let sum = Summation {
            kernel: &kernel,
            m,
            rho0,
        };
        let all = surface_heights(&x, &z, &probes, sum);
        for (k, &xp) in probes.iter().enumerate() {
            // one probe's column on its own, as a filter over the particles
            let mut column: Vec<Entry> = (x.iter().zip(&z).enumerate())
                .filter(|(_, (&xi, _))| (xi - xp).abs() < kernel.support())
                .map(|(i, (&xi, &zi))| (xi - xp, zi, i as u32))
                .collect();
            let one = column_surface(&mut column, sum);
            assert_eq!(
                all[k].map(f64::to_bits),
                one.map(f64::to_bits),
                "probe {xp}"
            );
        }
        assert!(all[4].is_none(), "x = 0.9 m is dry");
        assert!(
            all[1].is_some_and(|s| (s - 0.125).abs() < 0.01),
            "{:?}",
            all[1]
        );
    }
}
