//! Damping screens (docs/model.md#d12-damping-screens): rows of ghost particles at fixed x over
//! the tank height. Each step interpolates the fluid velocity at every ghost, applies the
//! Morison force of the screen to it and distributes the reaction back onto the fluid near the
//! screen. A scene without screens has no screen stage at all.

use crate::fluid::FluidState;
use crate::kernel::Wendland;
use crate::lattice::Lattice;
use crate::memory::{self, OutOfMemory};
use crate::params::Parameters;
use crate::scene::Scene;
use rayon::prelude::*;

/// The screens of a scene: geometry, coefficients, their memory of the last step and scratch.
#[derive(Clone, Debug)]
pub(crate) struct Screens {
    /// Screen kernel W(r; h_s), h_s = `screen_options.h_factor` h.
    kernel: Wendland,
    /// Shepard-normalise the interpolated ghost velocity (scene `screen_options.shepard`).
    shepard: bool,
    /// Screen positions (m).
    x: Vec<f64>,
    /// Pressure-loss coefficients Cl.
    loss: Vec<f64>,
    /// Added-mass coefficients Cm.
    added_mass: Vec<f64>,
    /// Added-mass areas per unit height A_s (m).
    area: Vec<f64>,
    /// Ghost spacing (m): the lattice's vertical spacing.
    ghost_spacing: f64,
    /// Ghosts per screen.
    ghosts: usize,
    /// Ghost velocities of the last step, screen by screen (m/s; state: the added-mass term
    /// differentiates them).
    pub ghost_velocity: Vec<f64>,
    /// Whether [`Screens::ghost_velocity`] holds a step's values (false at the start).
    pub have_previous: bool,
    /// Horizontal force of each screen on the tank in the last step (N/m).
    pub force: Vec<f64>,
    /// Scratch of each screen (the screens are processed in parallel).
    work: Vec<ScreenWork>,
}

/// Scratch of one screen's stage (no allocation once sized).
#[derive(Clone, Debug)]
struct ScreenWork {
    /// Per ghost: sum_f V_f u_f W_gf, the un-normalised interpolated velocity (m/s).
    velocity_sum: Vec<f64>,
    /// Per ghost: sum_f W_gf (1/m2).
    weight_sum: Vec<f64>,
    /// Per ghost: sum_f V_f W_gf, the Shepard normaliser.
    volume_weight_sum: Vec<f64>,
    /// Per ghost: its reaction per unit kernel weight, −F_g / sum_f W_gf (F_g the ghost's
    /// force per unit breadth, N/m).
    reaction_per_weight: Vec<f64>,
    /// Fluid particles within the screen kernel's reach of the screen.
    band: Vec<u32>,
    /// Ghosts lo..hi within the reach of each band particle.
    ghost_range: Vec<(u32, u32)>,
    /// Reaction force of the screen on each band particle (N/m), applied in screen order.
    reaction: Vec<f64>,
    /// Kernel weights W_gf of the (band particle, ghost) pairs, in band order.
    weights: Vec<f64>,
}

impl Screens {
    /// The screens of a scene (None without screens), their scratch sized for the particles
    /// near each screen at rest with room for twice as many (it grows, fallibly, beyond).
    pub fn of(scene: &Scene, lat: &Lattice, h: f64) -> Result<Option<Screens>, OutOfMemory> {
        if scene.screens.is_empty() {
            return Ok(None);
        }
        let what = "the screens";
        let kernel = Wendland::new(scene.screen_options.h_factor * h);
        let reach = kernel.support();
        let ghosts = ((scene.tank.height / lat.dz) - 1e-9).ceil() as usize;
        let ns = scene.screens.len();
        let rows = (scene.tank.depth / lat.dz).round();
        let band = (2.0 * (2.0 * reach / lat.dx + 2.0) * rows).min(lat.fluid.len() as f64) as usize;
        let per_particle = (2.0 * reach / lat.dz) as usize + 2;
        let mut work = Vec::with_capacity(ns);
        for _ in 0..ns {
            work.push(ScreenWork {
                velocity_sum: memory::filled(ghosts, 0.0, what)?,
                weight_sum: memory::filled(ghosts, 0.0, what)?,
                volume_weight_sum: memory::filled(ghosts, 0.0, what)?,
                reaction_per_weight: memory::filled(ghosts, 0.0, what)?,
                band: memory::with_capacity(band, what)?,
                ghost_range: memory::with_capacity(band, what)?,
                reaction: memory::with_capacity(band, what)?,
                weights: memory::with_capacity(band * per_particle, what)?,
            });
        }
        let each = |f: fn(&crate::scene::Screen) -> f64| scene.screens.iter().map(f).collect();
        Ok(Some(Screens {
            kernel,
            shepard: scene.screen_options.shepard,
            x: scene
                .screens
                .iter()
                .map(|s| s.x * scene.tank.length)
                .collect(),
            loss: each(|s| s.cl),
            added_mass: each(|s| s.cm),
            area: each(|s| s.area),
            ghost_spacing: lat.dz,
            ghosts,
            ghost_velocity: memory::filled(ns * ghosts, 0.0, what)?,
            have_previous: false,
            force: memory::filled(ns, 0.0, what)?,
            work,
        }))
    }

    /// Number of ghost particles of all screens.
    pub fn n_ghosts(&self) -> usize {
        self.x.len() * self.ghosts
    }

    /// The screen stage of a step of size dt: ghost velocities, Morison forces
    /// ([`Screens::force`]) and their reaction on the fluid as the horizontal acceleration
    /// `accel_x` of each particle (m/s2). The screens are independent until their reactions are
    /// added to the fluid (in screen order).
    ///
    /// The scratch grows (fallibly) when more particles crowd near a screen than it holds.
    pub fn stage(
        &mut self,
        fluid: &FluidState,
        p: &Parameters,
        dt: f64,
        accel_x: &mut [f64],
    ) -> Result<(), OutOfMemory> {
        let m = p.particle_mass;
        let rho0 = p.rest_density;
        let vol = m / rho0;
        let lattice_sum = p.lattice_sum;
        let (x, z, u) = (&fluid.x, &fluid.z, &fluid.u);
        let (kernel, shepard, have_previous) = (self.kernel, self.shepard, self.have_previous);
        let (dzg, ng) = (self.ghost_spacing, self.ghosts);
        let reach = kernel.support();
        let (sx, loss, added_mass, area) = (&self.x, &self.loss, &self.added_mass, &self.area);
        // the reactions of the last step sit on its band particles only: clear just those (a
        // full-array clear from this thread would pull the other thread's block into its cache)
        for w in &self.work {
            for &i in &w.band {
                accel_x[i as usize] = 0.0;
            }
        }
        let n_screens = self.work.len();
        self.work
            .par_iter_mut()
            .zip(self.ghost_velocity.par_chunks_mut(ng))
            .zip(self.force.par_iter_mut())
            .enumerate()
            .with_min_len(crate::blocks::min_len(n_screens))
            .try_for_each(|(k, ((sw, u_prev), force))| -> Result<(), OutOfMemory> {
                let xs = sx[k];
                let what = "the screens";
                sw.band.clear();
                for (i, &x) in x.iter().enumerate() {
                    if (x - xs).abs() < reach {
                        memory::grow(&mut sw.band, 1, what)?;
                        sw.band.push(i as u32);
                    }
                }
                sw.velocity_sum.iter_mut().for_each(|v| *v = 0.0);
                sw.weight_sum.iter_mut().for_each(|v| *v = 0.0);
                sw.volume_weight_sum.iter_mut().for_each(|v| *v = 0.0);
                let ghost_range = |z: f64| {
                    // ghosts lo..hi (empty for a particle beyond the screen's top or bottom)
                    let lo = ((((z - reach) / dzg) - 0.5).ceil().max(0.0) as usize).min(ng);
                    let hi = ((((z + reach) / dzg) - 0.5).floor() as i64).min(ng as i64 - 1);
                    (lo, (hi + 1).max(lo as i64) as usize)
                };
                // one kernel evaluation per (particle, ghost) pair, kept for the distribution below
                sw.weights.clear();
                sw.ghost_range.clear();
                memory::grow(&mut sw.ghost_range, sw.band.len(), what)?;
                for &i in &sw.band {
                    let i = i as usize;
                    let (lo, hi) = ghost_range(z[i]);
                    sw.ghost_range.push((lo as u32, hi as u32));
                    let c0 = sw.weights.len();
                    memory::grow(&mut sw.weights, hi - lo, what)?;
                    sw.weights.resize(c0 + (hi - lo), 0.0);
                    let wgt = &mut sw.weights[c0..];
                    ghost_weights(&kernel, x[i] - xs, z[i], dzg, lo, wgt);
                    let sums = sw.velocity_sum[lo..hi]
                        .iter_mut()
                        .zip(&mut sw.volume_weight_sum[lo..hi])
                        .zip(&mut sw.weight_sum[lo..hi]);
                    for (((su, ssvw), ssw), &wgt) in sums.zip(&*wgt) {
                        *su += vol * u[i] * wgt;
                        *ssvw += vol * wgt;
                        *ssw += wgt;
                    }
                }
                // screen velocity U_s (un-normalised by default), drag + added mass per ghost
                let mut total = 0.0;
                for (g, up) in u_prev.iter_mut().enumerate() {
                    let ug = if shepard {
                        if sw.volume_weight_sum[g] > 0.5 * lattice_sum {
                            sw.velocity_sum[g] / sw.volume_weight_sum[g]
                        } else {
                            0.0
                        }
                    } else {
                        sw.velocity_sum[g]
                    };
                    let acc = if have_previous { (ug - *up) / dt } else { 0.0 };
                    *up = ug;
                    let f = morison_force(loss[k], added_mass[k], area[k], rho0, ug, acc) * dzg;
                    total += f;
                    // the ghost's reaction per unit kernel weight: -F_s / sum_f' W_sf'
                    sw.reaction_per_weight[g] = if sw.weight_sum[g] > 0.0 {
                        -f / sw.weight_sum[g]
                    } else {
                        0.0
                    };
                }
                *force = total;
                // reaction -F_s W_sf / sum_f' W_sf' from every ghost onto the fluid
                let mut c0 = 0;
                sw.reaction.clear();
                memory::grow(&mut sw.reaction, sw.ghost_range.len(), what)?;
                for &(lo, hi) in &sw.ghost_range {
                    let (lo, hi) = (lo as usize, hi as usize);
                    let wgt = &sw.weights[c0..c0 + (hi - lo)];
                    c0 += hi - lo;
                    let per_weight = &sw.reaction_per_weight[lo..hi];
                    let fi: f64 = per_weight.iter().zip(wgt).map(|(fr, w)| fr * w).sum();
                    sw.reaction.push(fi);
                }
                Ok(())
            })?;
        self.have_previous = true;
        for w in &self.work {
            for (&i, &fi) in w.band.iter().zip(&w.reaction) {
                accel_x[i as usize] += fi / m;
            }
        }
        Ok(())
    }
}

/// Morison force per unit height and breadth of one screen ghost:
/// `1/2 Cl rho |U_s| U_s + Cm rho A_s a_s` (docs/model.md#d12-damping-screens).
#[inline]
fn morison_force(cl: f64, cm: f64, area: f64, rho0: f64, ug: f64, acc: f64) -> f64 {
    0.5 * cl * rho0 * ug.abs() * ug + cm * rho0 * area * acc
}

/// Screen-kernel weights W_sf(h_s) of one fluid particle (dx from the screen, height z) and the
/// consecutive ghosts lo, lo + 1, … at heights (g + 1/2) dzg, one per element of `out`.
fn ghost_weights(kernel: &Wendland, dx: f64, z: f64, dzg: f64, lo: usize, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked just above).
        unsafe { ghost_weights_avx(kernel, dx, z, dzg, lo, out) };
        return;
    }
    ghost_weights_generic(kernel, dx, z, dzg, lo, out);
}

/// [`ghost_weights_generic`] compiled with AVX (correctly rounded sqrt: the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn ghost_weights_avx(
    kernel: &Wendland,
    dx: f64,
    z: f64,
    dzg: f64,
    lo: usize,
    out: &mut [f64],
) {
    ghost_weights_generic(kernel, dx, z, dzg, lo, out);
}

#[inline(always)]
fn ghost_weights_generic(kernel: &Wendland, dx: f64, z: f64, dzg: f64, lo: usize, out: &mut [f64]) {
    for (k, w) in out.iter_mut().enumerate() {
        let dz = z - ((lo + k) as f64 + 0.5) * dzg;
        *w = kernel.w_select((dx * dx + dz * dz).sqrt());
    }
}
