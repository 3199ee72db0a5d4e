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
        put: impl FnMut(usize, Option<f64>),
    ) {
        self.clear(probes.len());
        let reach = sum.kernel.support();
        for (i, (&xi, &zi)) in x.iter().zip(z).enumerate() {
            self.push(i, xi, zi, probes, reach);
        }
        self.surfaces(sum, put);
    }

    /// Empty columns for `n` probes (their buffers kept).
    pub(crate) fn clear(&mut self, n: usize) {
        self.0.resize_with(n, Vec::new);
        self.0.iter_mut().for_each(Vec::clear);
    }

    /// Particle i at (xi, zi) into the column of every probe (m) within `reach` (m) of it;
    /// pushed in particle order, the columns are those of one pass over the particles.
    #[inline]
    pub(crate) fn push(&mut self, i: usize, xi: f64, zi: f64, probes: &[f64], reach: f64) {
        for (column, &xp) in self.0.iter_mut().zip(probes) {
            if (xi - xp).abs() < reach {
                column.push((xi - xp, zi, i as u32));
            }
        }
    }

    /// [`Columns::surface_heights`] with the columns gathered from `candidates` (rebuilt first
    /// when a particle has moved too far since their build), from about a twentieth of the
    /// particles. Each column comes sorted by height: the candidates are kept in the order of
    /// the last read, in which a step moves few of them past another, so an insertion sort puts
    /// them in order in about one comparison each. The order by height is a total one, so the
    /// columns are sorted as [`column_surface`] sorts them: the same bits.
    pub(crate) fn surface_heights_from(
        &mut self,
        candidates: &mut Candidates,
        (x, z): (&[f64], &[f64]),
        probes: &[f64],
        sum: Summation,
        put: impl FnMut(usize, Option<f64>),
    ) {
        let reach = sum.kernel.support();
        candidates.refresh(x, probes, reach);
        self.clear(probes.len());
        for ((column, order), &xp) in self.0.iter_mut().zip(&mut candidates.members).zip(probes) {
            // room for every particle: a column never grows again once warm
            column.reserve(x.len());
            column.extend(order.iter().map(|&i| {
                let i = i as usize;
                (x[i] - xp, z[i], i as u32)
            }));
            insertion_sort(column, higher_first);
            order.clear();
            order.extend(column.iter().map(|e| e.2));
            column.retain(|e| e.0.abs() < reach);
        }
        self.surfaces(sum, put);
    }

    /// The surface height of each gathered column, given to `put` with the probe's index.
    pub(crate) fn surfaces(&mut self, sum: Summation, mut put: impl FnMut(usize, Option<f64>)) {
        for (k, column) in self.0.iter_mut().enumerate() {
            put(k, column_surface(column, sum));
        }
    }
}

/// The particles that may be in each probe's column (Verlet lists for the probes): those within
/// the column's half width `reach` plus twice [`CANDIDATE_SLACK`] supports of the probe when
/// they were built. Valid while no particle has moved more than the slack in x since: a
/// particle outside the lists is then still more than `reach` from the probe (with the slack's
/// second half to spare for rounding). Checked at every read, so they stay right whatever moved
/// the particles (a step, a restore, a shift).
#[derive(Clone, Debug, Default)]
pub(crate) struct Candidates {
    /// x of each particle when the lists were built (m).
    built_at: Vec<f64>,
    /// Each probe's candidates: in particle order when built, then in the order by height of
    /// the last read ([`Columns::surface_heights_from`]).
    members: Vec<Vec<u32>>,
    /// The half width `reach` (m) and probe positions the lists were built for.
    built_for: (f64, Vec<f64>),
    /// Builds so far.
    builds: u64,
}

/// Displacement in x, in kernel supports, that [`Candidates`] tolerate before a rebuild (a
/// quarter of the smoothing length: at T3 resonance, a build every few tens of reads).
pub(crate) const CANDIDATE_SLACK: f64 = 0.125;

impl Candidates {
    /// Rebuild the lists when a particle has moved more than the slack since their build (or
    /// is not finite), or when the particles, probes or reach are others.
    fn refresh(&mut self, x: &[f64], probes: &[f64], reach: f64) {
        let slack = CANDIDATE_SLACK * reach;
        let same = self.built_at.len() == x.len()
            && self.built_for.0 == reach
            && self.built_for.1 == probes;
        // one flag over all particles (no early exit: the loop vectorises); a NaN is never
        // within the slack
        let moved = !same
            || x.iter().zip(&self.built_at).fold(false, |moved, (a, b)| {
                let within = (a - b).abs() < slack;
                moved | !within
            });
        if !moved {
            return;
        }
        self.builds += 1;
        self.built_at.clear();
        self.built_at.extend_from_slice(x);
        self.built_for.0 = reach;
        self.built_for.1.clear();
        self.built_for.1.extend_from_slice(probes);
        self.members.resize_with(probes.len(), Vec::new);
        let wide = reach + 2.0 * slack;
        for (members, &xp) in self.members.iter_mut().zip(probes) {
            members.clear();
            members.reserve(x.len());
            members.extend(
                x.iter()
                    .enumerate()
                    .filter(|&(_, &xi)| (xi - xp).abs() < wide)
                    .map(|(i, _)| i as u32),
            );
        }
    }

    /// Builds of the lists so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }
}

/// The surface height of one probe's column: its particles as (x − xp, z, index), in particle
/// order (reordered by height here).
///
/// The search needs the column sorted by height (highest first, equal heights in particle
/// order), but only down to one support below the lowest sample it takes, in practice a few
/// rows under the top. So the particles within [`BAND`] supports of the top are moved to the
/// front and sorted alone; only a search that reaches below them sorts the rest and starts
/// again. The order is a total one, so the band sorted alone is the top of the whole column
/// sorted: the same samples, the same bits.
fn column_surface(column: &mut [Entry], sum: Summation) -> Option<f64> {
    let reach = sum.kernel.support();
    let ztop = column.iter().map(|e| e.1).max_by(f64::total_cmp)?;
    let band = ztop - BAND * reach;
    let mut k = 0;
    for i in 0..column.len() {
        if column[i].1 >= band {
            column.swap(i, k);
            k += 1;
        }
    }
    column[..k].sort_unstable_by(higher_first);
    match search(&column[..k], band, sum) {
        Ok(found) => found,
        Err(BelowBand) => {
            column[k..].sort_unstable_by(higher_first);
            search(column, f64::NEG_INFINITY, sum).unwrap_or(None)
        }
    }
}

/// The order of a column by height: highest first, equal heights in particle order (a total
/// order, so every sort gives the same column).
fn higher_first(a: &Entry, b: &Entry) -> std::cmp::Ordering {
    b.1.total_cmp(&a.1).then(a.2.cmp(&b.2))
}

/// Sort `v` by `order` in place, moving each element down past the greater ones before it: in
/// about one comparison per element when few are out of order.
fn insertion_sort<T: Copy>(v: &mut [T], order: impl Fn(&T, &T) -> std::cmp::Ordering) {
    for i in 1..v.len() {
        let item = v[i];
        let mut j = i;
        while j > 0 && order(&item, &v[j - 1]).is_lt() {
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = item;
    }
}

/// A window [first, last) over a column sorted by height, highest first: its particles within
/// one support of some height of [zlo, zhi], for ranges that move down.
#[derive(Default)]
struct Window {
    first: usize,
    last: usize,
}

impl Window {
    /// `m sum_j W` with each particle j of the window at its nearest distance to the segment
    /// x = xp, z in [zlo, zhi]: the density at zq for zlo = zhi = zq, and over a run of samples
    /// a bound of the density at each (W falls with the distance).
    fn sum(&mut self, column: &[Entry], zlo: f64, zhi: f64, sum: Summation) -> f64 {
        let reach = sum.kernel.support();
        while self.first < column.len() && column[self.first].1 >= zhi + reach {
            self.first += 1;
        }
        while self.last < column.len() && column[self.last].1 > zlo - reach {
            self.last += 1;
        }
        // first <= last: a particle at or above zhi + reach is also above zlo - reach
        let s: f64 = column[self.first..self.last]
            .iter()
            .map(|&(dx, z, _)| {
                let dz = if z > zhi {
                    z - zhi
                } else if z < zlo {
                    zlo - z
                } else {
                    0.0
                };
                sum.kernel.w((dx * dx + dz * dz).sqrt())
            })
            .sum();
        s * sum.m
    }
}

/// Supports below the top of a column that [`column_surface`] sorts first.
const BAND: f64 = 3.0;

/// A search of [`search`] that needs particles below the sorted band.
struct BelowBand;

/// The surface search of [`column_surface`] over `column`, sorted by height, which holds every
/// particle of the probe's column at or above `band` (m): `Err` when a sample needs particles
/// below it.
fn search(column: &[Entry], band: f64, sum: Summation) -> Result<Option<f64>, BelowBand> {
    let reach = sum.kernel.support();
    let (mut samples, mut runs) = (Window::default(), Window::default());
    let within = |window: &mut Window, zlo: f64, zhi: f64| {
        if zlo - reach < band {
            return Err(BelowBand);
        }
        Ok(window.sum(column, zlo, zhi, sum))
    };
    let mut density = |zq: f64| within(&mut samples, zq, zq);
    let mut bound = |zlo: f64, zhi: f64| within(&mut runs, zlo, zhi);
    let ztop = column[0].1;
    let target = 0.5 * sum.rho0;
    let step = 0.05 * sum.kernel.h;
    // The samples zq, from one support above the top down by `step`: the surface is the first
    // one at or above the target, interpolated with the one before. Runs of SKIP samples whose
    // bound is under the target are not sampled: W falls with the distance, so the bound (each
    // particle at its nearest distance to the run) is at least the density at every sample of
    // the run, and the same sample is found with the same value as by sampling each one.
    const SKIP: usize = 8;
    let mut zq = ztop + reach;
    let mut prev = Some(density(zq)?);
    while zq > -reach {
        let (zhi, mut zlo, mut run) = (zq - step, zq, 0);
        while run < SKIP && zlo > -reach {
            zlo -= step;
            run += 1;
        }
        if bound(zlo, zhi)? < target * (1.0 - 1e-9) {
            (zq, prev) = (zlo, None);
            continue;
        }
        let mut before = match prev {
            Some(d) => d,
            None => density(zq)?,
        };
        for _ in 0..run {
            let znext = zq - step;
            let d = density(znext)?;
            if d >= target {
                let frac = (target - d) / (before - d);
                return Ok(Some(znext + frac * step));
            }
            before = d;
            zq = znext;
        }
        prev = Some(before);
    }
    Ok(None)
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

    /// A `put` for [`Columns::surface_heights`] that writes probe k's surface height, measured
    /// from the still level (a dry column at 0 m), into `eta[k]`.
    pub fn zeroed<'a>(&'a self, eta: &'a mut [f64]) -> impl FnMut(usize, Option<f64>) + 'a {
        move |k, h| eta[k] = h.unwrap_or(0.0) - self.at_probe(k)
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

    /// The plain search: the column fully sorted, every sample taken.
    fn sampled_at_every_step(column: &mut [Entry], sum: Summation) -> Option<f64> {
        let Summation { kernel, m, rho0 } = sum;
        let reach = kernel.support();
        column.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.2.cmp(&b.2)));
        let density = |zq: f64| -> f64 {
            let s: f64 = (column.iter())
                .filter(|e| (e.1 - zq).abs() < reach)
                .map(|&(dx, z, _)| kernel.w((dx * dx + (z - zq) * (z - zq)).sqrt()))
                .sum();
            s * m
        };
        let (target, step) = (0.5 * rho0, 0.05 * kernel.h);
        let mut zq = column.first()?.1 + reach;
        let mut prev = density(zq);
        while zq > -reach {
            let znext = zq - step;
            let d = density(znext);
            if d >= target {
                return Some(znext + (target - d) / (prev - d) * step);
            }
            prev = d;
            zq = znext;
        }
        None
    }

    /// Water (1000 kg/m3) at spacing `dp` summed with `kernel`.
    fn water(kernel: &Wendland, dp: f64) -> Summation<'_> {
        Summation {
            kernel,
            m: 1000.0 * dp * dp,
            rho0: 1000.0,
        }
    }

    /// Uniform draws in [0, 1) from a xorshift generator seeded with `seed`.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The search sorting only the top band and skipping runs under their bound finds the
    /// same bits as sampling every step of the fully sorted column: over disturbed lattices,
    /// with drops and spray above the surface (some far enough to need the whole column), and
    /// with columns too sparse to reach the target.
    #[test]
    fn the_band_and_the_skipped_runs_give_the_same_bits_as_every_sample() {
        let (dp, h) = (0.007, 0.0091);
        let kernel = Wendland::new(h);
        let sum = water(&kernel, dp);
        let mut uniform = uniform(0x9e37_79b9_7f4a_7c15);
        let (mut found, mut below_band, mut dry) = (0, 0, 0);
        for case in 0..400 {
            let mut column: Vec<Entry> = Vec::new();
            let rows = 2 + case % 17;
            let jitter = 0.3 * dp * uniform();
            for i in 0..6 {
                for j in 0..rows {
                    let dx = (i as f64 - 2.5) * dp + jitter * (uniform() - 0.5);
                    let z = (j as f64 + 0.5) * dp + jitter * (uniform() - 0.5);
                    column.push((dx, z, column.len() as u32));
                }
            }
            let top = rows as f64 * dp;
            // drops and spray: up to 5 particles as far as 8 supports above the surface
            for _ in 0..(case % 6) {
                let dz = 8.0 * kernel.support() * uniform().powi(2);
                let dx = 4.0 * h * (uniform() - 0.5);
                column.push((dx, top + dz, column.len() as u32));
            }
            if case % 7 == 0 {
                // a sparse column: every other particle gone
                column = (column.into_iter().enumerate())
                    .filter(|(k, _)| k % 2 == 0)
                    .map(|(_, e)| e)
                    .collect();
            }
            // gathered in particle order, as the probes do
            column.sort_by_key(|e| e.2);
            let mut plain = column.clone();
            let expected = sampled_at_every_step(&mut plain, sum);
            let got = column_surface(&mut column, sum);
            assert_eq!(
                got.map(f64::to_bits),
                expected.map(f64::to_bits),
                "case {case}: {got:?} against {expected:?}"
            );
            let ztop = plain[0].1;
            match expected {
                Some(s) if s < ztop - (BAND - 1.0) * kernel.support() => below_band += 1,
                Some(_) => found += 1,
                None => dry += 1,
            }
        }
        assert!(
            found > 100 && below_band > 10 && dry > 0,
            "cases: {found} in the band, {below_band} below it, {dry} without a surface"
        );
    }

    /// Wave heights read from the probes' candidate lists give the same bits as a pass over
    /// every particle, read after read, while the particles drift (the lists rebuilt once a
    /// particle has moved more than the slack), jump (a restore) or turn NaN.
    #[test]
    fn the_candidate_lists_give_the_same_bits_as_every_particle() {
        let (dp, h) = (0.01, 0.013);
        let kernel = Wendland::new(h);
        let sum = water(&kernel, dp);
        let (mut x, mut z) = (Vec::new(), Vec::new());
        for i in 0..40 {
            for j in 0..12 {
                x.push((i as f64 + 0.5) * dp);
                z.push((j as f64 + 0.5) * dp);
            }
        }
        let probes = [0.0, 0.05, 0.123, 0.2, 0.39];
        let mut uniform = uniform(0x2545_f491_4f6c_dd1d);
        let (mut candidates, mut columns) = (Candidates::default(), Columns::default());
        let reads = 600;
        for read in 0..reads {
            // a standing wave's drift, a tenth of a spacing per read at most, and jitter
            let phase = 0.05 * read as f64;
            for (xi, zi) in x.iter_mut().zip(z.iter_mut()) {
                let s = (std::f64::consts::PI * *xi / 0.4).cos();
                *xi += 0.1 * dp * phase.cos() * (1.0 - s * s) + 0.01 * dp * (uniform() - 0.5);
                *zi += 0.05 * dp * phase.sin() * s + 0.01 * dp * (uniform() - 0.5);
            }
            if read % 97 == 50 {
                // a restore: particles swap places across the probes
                let n = x.len();
                x.swap(7, n - 8);
                z.swap(7, n - 8);
            }
            let nan = read % 150 == 149;
            if nan {
                x[100] = f64::NAN;
            }
            let mut every = vec![f64::NAN; probes.len()];
            Columns::default()
                .surface_heights(&x, &z, &probes, sum, |k, h| every[k] = h.unwrap_or(-1.0));
            let mut from = vec![f64::NAN; probes.len()];
            columns.surface_heights_from(&mut candidates, (&x, &z), &probes, sum, |k, h| {
                from[k] = h.unwrap_or(-1.0)
            });
            assert_eq!(
                from.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                every.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "read {read}: {from:?} against {every:?}"
            );
            if nan {
                x[100] = 0.5 * (x[99] + x[101]);
            }
        }
        let builds = candidates.builds();
        assert!(
            builds > 20 && builds < reads as u64 / 3,
            "{builds} builds in {reads} reads"
        );
    }
}
