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
    /// Each screen's position and Morison coefficients.
    each: Vec<Screen>,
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
    /// Per ghost: its kernel sums over the band.
    sums: Vec<GhostSums>,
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
                sums: memory::filled(ghosts, GhostSums::default(), what)?,
                reaction_per_weight: memory::filled(ghosts, 0.0, what)?,
                band: memory::with_capacity(band, what)?,
                ghost_range: memory::with_capacity(band, what)?,
                reaction: memory::with_capacity(band, what)?,
                weights: memory::with_capacity(band * per_particle, what)?,
            });
        }
        Ok(Some(Screens {
            kernel,
            shepard: scene.screen_options.shepard,
            each: scene
                .screens
                .iter()
                .map(|s| Screen {
                    x: s.x * scene.tank.length,
                    loss: s.cl,
                    added_mass: s.cm,
                    area: s.area,
                })
                .collect(),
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
        self.each.len() * self.ghosts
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
        let input = StageInput {
            x: &fluid.x,
            z: &fluid.z,
            u: &fluid.u,
            kernel: self.kernel,
            shepard: self.shepard,
            have_previous: self.have_previous,
            ghost_spacing: self.ghost_spacing,
            ghosts: self.ghosts,
            rest_density: p.rest_density,
            volume: m / p.rest_density,
            lattice_sum: p.lattice_sum,
            dt,
        };
        // the reactions of the last step sit on its band particles only: clear just those (a
        // full-array clear from this thread would pull the other thread's block into its cache)
        for w in &self.work {
            for &i in &w.band {
                accel_x[i as usize] = 0.0;
            }
        }
        let n_screens = self.work.len();
        let each = &self.each;
        self.work
            .par_iter_mut()
            .zip(self.ghost_velocity.par_chunks_mut(self.ghosts))
            .zip(self.force.par_iter_mut())
            .enumerate()
            .with_min_len(crate::blocks::min_len(n_screens))
            .try_for_each(|(k, ((sw, u_prev), force))| -> Result<(), OutOfMemory> {
                *force = sw.stage(&input, &each[k], u_prev)?;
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

/// The kernel sums of one ghost over the fluid particles near it.
#[derive(Clone, Copy, Debug, Default)]
struct GhostSums {
    /// sum_f V_f u_f W_gf, the un-normalised interpolated velocity (m/s).
    velocity: f64,
    /// sum_f V_f W_gf, the Shepard normaliser.
    volume_weight: f64,
    /// sum_f W_gf (1/m2).
    weight: f64,
}

/// What every screen's stage of a step reads.
struct StageInput<'a> {
    /// Fluid positions and horizontal velocities at the start of the step.
    x: &'a [f64],
    z: &'a [f64],
    u: &'a [f64],
    kernel: Wendland,
    shepard: bool,
    have_previous: bool,
    ghost_spacing: f64,
    ghosts: usize,
    /// rho0 (kg/m3).
    rest_density: f64,
    /// Particle volume m / rho0 (m2).
    volume: f64,
    /// Kernel sum of the full lattice (1/m2), the Shepard normaliser's threshold.
    lattice_sum: f64,
    /// Step size (s).
    dt: f64,
}

/// One screen's position and Morison coefficients.
#[derive(Clone, Debug)]
struct Screen {
    /// Position (m).
    x: f64,
    /// Pressure-loss coefficient Cl.
    loss: f64,
    /// Added-mass coefficient Cm.
    added_mass: f64,
    /// Added-mass area per unit height A_s (m).
    area: f64,
}

impl ScreenWork {
    /// One screen's stage: its band, ghost velocities (`u_prev`: those of the last step, then
    /// of this one), the reaction on each band particle; returns the screen's force on the tank
    /// (N/m). Compiled for AVX when the CPU has it (the same operations, so the same bits: no
    /// FMA, correctly rounded sqrt, exact floor and ceil).
    fn stage(
        &mut self,
        input: &StageInput,
        screen: &Screen,
        u_prev: &mut [f64],
    ) -> Result<f64, OutOfMemory> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX (checked just above).
            return unsafe { self.stage_avx(input, screen, u_prev) };
        }
        self.stage_generic(input, screen, u_prev)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn stage_avx(
        &mut self,
        input: &StageInput,
        screen: &Screen,
        u_prev: &mut [f64],
    ) -> Result<f64, OutOfMemory> {
        self.stage_generic(input, screen, u_prev)
    }

    #[inline(always)]
    fn stage_generic(
        &mut self,
        input: &StageInput,
        screen: &Screen,
        u_prev: &mut [f64],
    ) -> Result<f64, OutOfMemory> {
        let &StageInput {
            x,
            z,
            u,
            kernel,
            shepard,
            have_previous,
            ghost_spacing: dzg,
            ghosts: ng,
            rest_density: rho0,
            volume: vol,
            lattice_sum,
            dt,
        } = input;
        let reach = kernel.support();
        let xs = screen.x;
        let what = "the screens";
        self.band.clear();
        for (i, &x) in x.iter().enumerate() {
            if (x - xs).abs() < reach {
                memory::grow(&mut self.band, 1, what)?;
                self.band.push(i as u32);
            }
        }
        self.sums.fill(GhostSums::default());
        let ghost_range = |z: f64| {
            // ghosts lo..hi (empty for a particle beyond the screen's top or bottom)
            let lo = ((((z - reach) / dzg) - 0.5).ceil().max(0.0) as usize).min(ng);
            let hi = ((((z + reach) / dzg) - 0.5).floor() as i64).min(ng as i64 - 1);
            (lo, (hi + 1).max(lo as i64) as usize)
        };
        // one kernel evaluation per (particle, ghost) pair, kept for the distribution below
        self.weights.clear();
        self.ghost_range.clear();
        memory::grow(&mut self.ghost_range, self.band.len(), what)?;
        for &i in &self.band {
            let i = i as usize;
            let (lo, hi) = ghost_range(z[i]);
            self.ghost_range.push((lo as u32, hi as u32));
            let c0 = self.weights.len();
            memory::grow(&mut self.weights, hi - lo, what)?;
            self.weights
                .extend(ghost_weights(&kernel, x[i] - xs, z[i], dzg, lo..hi));
            for (s, &wgt) in self.sums[lo..hi].iter_mut().zip(&self.weights[c0..]) {
                s.velocity += vol * u[i] * wgt;
                s.volume_weight += vol * wgt;
                s.weight += wgt;
            }
        }
        // screen velocity U_s (un-normalised by default), drag + added mass per ghost
        let mut total = 0.0;
        for (g, up) in u_prev.iter_mut().enumerate() {
            let s = self.sums[g];
            let ug = if shepard {
                if s.volume_weight > 0.5 * lattice_sum {
                    s.velocity / s.volume_weight
                } else {
                    0.0
                }
            } else {
                s.velocity
            };
            let acc = if have_previous { (ug - *up) / dt } else { 0.0 };
            *up = ug;
            let f = morison_force(screen.loss, screen.added_mass, screen.area, rho0, ug, acc) * dzg;
            total += f;
            // the ghost's reaction per unit kernel weight: -F_s / sum_f' W_sf'
            self.reaction_per_weight[g] = if s.weight > 0.0 { -f / s.weight } else { 0.0 };
        }
        // reaction -F_s W_sf / sum_f' W_sf' from every ghost onto the fluid
        let mut c0 = 0;
        self.reaction.clear();
        memory::grow(&mut self.reaction, self.ghost_range.len(), what)?;
        for &(lo, hi) in &self.ghost_range {
            let (lo, hi) = (lo as usize, hi as usize);
            let wgt = &self.weights[c0..c0 + (hi - lo)];
            c0 += hi - lo;
            let per_weight = &self.reaction_per_weight[lo..hi];
            let fi: f64 = per_weight.iter().zip(wgt).map(|(fr, w)| fr * w).sum();
            self.reaction.push(fi);
        }
        Ok(total)
    }
}

/// Morison force per unit height and breadth of one screen ghost:
/// `1/2 Cl rho |U_s| U_s + Cm rho A_s a_s` (docs/model.md#d12-damping-screens).
#[inline]
fn morison_force(cl: f64, cm: f64, area: f64, rho0: f64, ug: f64, acc: f64) -> f64 {
    0.5 * cl * rho0 * ug.abs() * ug + cm * rho0 * area * acc
}

/// Screen-kernel weights W_sf(h_s) of one fluid particle (dx from the screen, height z) and the
/// ghosts g of `ghosts` at heights (g + 1/2) dzg.
#[inline(always)]
fn ghost_weights(
    kernel: &Wendland,
    dx: f64,
    z: f64,
    dzg: f64,
    ghosts: std::ops::Range<usize>,
) -> impl Iterator<Item = f64> + '_ {
    // (a ghost index fits in u32, whose conversion to f64 has a vector instruction)
    ghosts.map(move |g| {
        let dz = z - (g as u32 as f64 + 0.5) * dzg;
        kernel.w_select((dx * dx + dz * dz).sqrt())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stage compiled for AVX and the SSE2 build give the same bits (forces, ghost velocities,
    /// reactions) on a moving liquid, in both screen-velocity forms.
    #[test]
    fn avx_stage_is_the_generic_stage_bit_for_bit() {
        for shepard in [false, true] {
            let mut scene = Scene::t3_with_screens();
            scene.screen_options.shepard = shepard;
            let lat = Lattice::new(&scene).unwrap();
            let p = Parameters::new(&scene, &lat);
            let mut fluid =
                FluidState::at_rest(&lat, p.rest_density, p.gravity, p.still_depth).unwrap();
            // a sloshing-like velocity field and a lattice stirred by a fraction of dp
            for (i, ((x, z), u)) in (fluid.x.iter_mut().zip(fluid.z.iter_mut()))
                .zip(fluid.u.iter_mut())
                .enumerate()
            {
                let s = (i as f64 * 0.618_034).fract() - 0.5;
                *x += 0.3 * lat.dx * s;
                *z += 0.2 * lat.dz * (2.0 * s).sin();
                *u = 0.05 * (3.0 * *x).cos() + 0.01 * s;
            }
            let screens = Screens::of(&scene, &lat, p.smoothing_length)
                .unwrap()
                .unwrap();
            let input = StageInput {
                x: &fluid.x,
                z: &fluid.z,
                u: &fluid.u,
                kernel: screens.kernel,
                shepard,
                have_previous: true,
                ghost_spacing: screens.ghost_spacing,
                ghosts: screens.ghosts,
                rest_density: p.rest_density,
                volume: p.particle_mass / p.rest_density,
                lattice_sum: p.lattice_sum,
                dt: 5e-4,
            };
            for (k, work) in screens.work.iter().enumerate() {
                let screen = &screens.each[k];
                let run = |avx: bool| {
                    let mut w = work.clone();
                    let mut u_prev = vec![0.01; screens.ghosts];
                    let force = if avx {
                        w.stage(&input, screen, &mut u_prev).unwrap()
                    } else {
                        w.stage_generic(&input, screen, &mut u_prev).unwrap()
                    };
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    (
                        force.to_bits(),
                        bits(&u_prev),
                        bits(&w.reaction),
                        w.band.len(),
                    )
                };
                let (a, g) = (run(true), run(false));
                assert!(a.3 > 100, "band of screen {k}: {} particles", a.3);
                assert!(f64::from_bits(a.0) != 0.0, "screen {k} has no force");
                assert_eq!(a, g, "screen {k}, shepard {shepard}");
            }
        }
    }
}
