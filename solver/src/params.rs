//! The numerical parameters of a built solver, derived once from its [`Scene`]: every figure the
//! passes of a step read, with its unit and meaning (docs/model.md cites the equations).

use crate::kernel::Wendland;
use crate::lattice::Lattice;
use crate::scene::{DensityOption, Domain, ForceMethod, PressureScheme, Scene};

/// The density term of the PPE source (docs/model.md#d7-pressure-poisson-equation) acts only on
/// particles whose kernel-summation density is at least this fraction of the full-lattice value:
/// near the free surface the kernel is truncated and the density deficit is geometric, not a
/// volume error. Measured (T3, at rest): applying it there drives a pseudo-acoustic breathing
/// mode (Fz ±30 %).
pub const INTERIOR_DENSITY: f64 = 0.97;

/// Bound on the relative density error fed to the PPE blend
/// (docs/model.md#d7-pressure-poisson-equation); keeps the density-invariant term a slow drift
/// correction (measured: at rest T3 settles after a one-off surface relaxation of ~0.5 dp, where
/// the continuity option keeps rising ~2 mm/s).
pub const DRIFT_CAP: f64 = 0.005;

/// Time constant of the explicit scheme's volume hold (s),
/// docs/model.md#volume-hold-of-the-explicit-scheme: the liquid is stretched vertically at the rate
/// (relative error of the mean interior density) / this time. Measured on T3 at rest (stretch
/// about the floor): 0.1 s leaves the largest probe reading at 0.043 dp over 10 s, 0.2 s
/// 0.047 dp, 0.5 s 0.055 dp.
pub const VOLUME_HOLD_TIME: f64 = 0.1;

/// Numerical and physical parameters of a built solver (SI units; per unit breadth where the
/// model is 2-D). Defaults are those of the scene ([`Scene::default`], docs/scene.md).
#[derive(Clone, Debug)]
pub(crate) struct Parameters {
    /// Rest density of the liquid rho0 (kg/m3); scene `liquid.rho`.
    pub rest_density: f64,
    /// Kinematic viscosity nu (m2/s), docs/model.md#d4-laplacian-and-viscosity; scene
    /// `liquid.nu`. Zero leaves the viscous term out of the prediction.
    pub viscosity: f64,
    /// Gravitational acceleration g (m/s2), along −z; scene `liquid.g`.
    pub gravity: f64,
    /// Internal time step dt (s): the step of the grid of `Solver::advance` and the largest
    /// raw step; scene `numerics.dt`.
    pub time_step: f64,
    /// Mass of one fluid particle per unit breadth, m = rho0 dx dz of the start lattice (kg/m).
    pub particle_mass: f64,
    /// Smoothing length h = h_dp dp (m), docs/model.md#d1-kernel.
    pub smoothing_length: f64,
    /// The fluid kernel W(r; h), docs/model.md#d1-kernel.
    pub kernel: Wendland,
    /// Square of the Laplacian's regularisation, eta² = (eta_h h)² (m2),
    /// docs/model.md#d4-laplacian-and-viscosity; scene `numerics.eta_h`.
    pub laplacian_eta2: f64,
    /// Weight alpha of the density-invariant term in the blended PPE source (0 to 1),
    /// docs/model.md#d7-pressure-poisson-equation; scene `numerics.alpha`.
    pub ppe_blend: f64,
    /// Kernel-summation density below which a particle is on the free surface and has P = 0
    /// (kg/m3), docs/model.md#d9-free-surface; scene `numerics.free_surface` times rho0.
    pub free_surface_density: f64,
    /// Intermediate density of the PPE source (summation or continuity),
    /// docs/model.md#d6-intermediate-density; scene `numerics.density`.
    pub density: DensityOption,
    /// Kernel sum of a particle inside the full square lattice times dp², sum_j W(r_ij) dp²
    /// (dimensionless, 1.00665 at h = 1.4 dp): the summation density of an interior particle at
    /// rest over rho0.
    pub lattice_sum: f64,
    /// Kernel-summation density from which a particle counts as interior for the density term
    /// of the PPE source (kg/m3): [`INTERIOR_DENSITY`] × rho0 × the lattice sum.
    pub interior_density: f64,
    /// Bound on the relative density error of the PPE source, [`DRIFT_CAP`].
    pub density_error_cap: f64,
    /// Time constant of the volume hold (s), [`VOLUME_HOLD_TIME`]; the hold acts with the
    /// explicit pressure scheme only.
    pub volume_hold_time: f64,
    /// CFL number of the time-step limit dt <= cfl h / u_max, docs/model.md#time-step; scene
    /// `numerics.cfl`.
    pub cfl: f64,
    /// Interior length L of the tank (m).
    pub tank_length: f64,
    /// Wall height H of the tank (m).
    pub tank_height: f64,
    /// Still liquid depth h (m).
    pub still_depth: f64,
    /// Breadth b of the tank (m): the 2-D forces and masses per unit breadth are multiplied by it.
    pub breadth: f64,
    /// Radius of the wall-velocity interpolation, q_b h (m), docs/model.md#d11-walls; scene
    /// `containment.wall_velocity_q`.
    pub wall_velocity_reach: f64,
    /// Which estimate [`crate::Solver::force`] reports, docs/model.md#d13-tank-force; scene
    /// `numerics.force`.
    pub force_method: ForceMethod,
    /// Where fluid particles may be ([`Scene::domain`]): a particle outside ends the step.
    pub domain: Domain,
    /// The pressure step: explicit (one Jacobi update, docs/model.md#d8-explicit-pressure-update)
    /// or converged (module `ppe`); scene `numerics.pressure`.
    pub pressure: PressureScheme,
}

impl Parameters {
    /// The kernel summation the wave-height probes read the surface from.
    pub(crate) fn summation(&self) -> crate::probes::Summation<'_> {
        crate::probes::Summation {
            kernel: &self.kernel,
            m: self.particle_mass,
            rho0: self.rest_density,
        }
    }

    /// The parameters of a validated, resolved scene on its start lattice.
    pub fn new(scene: &Scene, lat: &Lattice) -> Parameters {
        let n = &scene.numerics;
        let smoothing_length = n.h_dp * n.dp;
        let kernel = Wendland::new(smoothing_length);
        let rest_density = scene.liquid.rho;
        Parameters {
            rest_density,
            viscosity: scene.liquid.nu,
            gravity: scene.liquid.g,
            time_step: n.dt,
            particle_mass: rest_density * lat.dx * lat.dz,
            smoothing_length,
            kernel,
            laplacian_eta2: (n.eta_h * smoothing_length).powi(2),
            ppe_blend: n.alpha,
            free_surface_density: n.free_surface * rest_density,
            density: n.density,
            lattice_sum: kernel.lattice_sum(n.dp),
            interior_density: INTERIOR_DENSITY * kernel.lattice_sum(n.dp) * rest_density,
            density_error_cap: DRIFT_CAP,
            volume_hold_time: VOLUME_HOLD_TIME,
            cfl: n.cfl,
            tank_length: scene.tank.length,
            tank_height: scene.tank.height,
            still_depth: scene.tank.depth,
            breadth: scene.tank.breadth,
            wall_velocity_reach: scene.containment.wall_velocity_q * smoothing_length,
            force_method: n.force,
            domain: scene.domain(),
            pressure: n.pressure,
        }
    }

    /// The vertical stretch rate of the volume hold
    /// (docs/model.md#volume-hold-of-the-explicit-scheme) for a step of size `dt` with mean
    /// interior kernel-summation density `mean` against the reference `reference` (kg/m3):
    /// (dt / tau) (mean − reference) / reference, the relative error bounded by
    /// [`Parameters::density_error_cap`].
    pub fn volume_stretch(&self, dt: f64, mean: f64, reference: f64) -> f64 {
        let cap = self.density_error_cap;
        let e = ((mean - reference) / reference).clamp(-cap, cap);
        dt / self.volume_hold_time * e
    }

    /// Whether a particle of kernel-summation density `rho_num` (kg/m3) is interior (at least
    /// [`INTERIOR_DENSITY`] of the lattice value): where the density term of D7 acts and what the
    /// volume hold averages over.
    #[inline(always)]
    pub fn is_interior(&self, rho_num: f64) -> bool {
        rho_num >= self.interior_density
    }

    /// The blended PPE source (docs/model.md#d7-pressure-poisson-equation) of a particle with
    /// kernel-summation density `rho_num` (kg/m3) and velocity divergence `div` (1/s,
    /// docs/model.md#d6-intermediate-density): the density term only in the interior, bounded
    /// by [`Parameters::density_error_cap`]; `inv_dt` = 1/dt, `inv_dt2` = 1/dt².
    #[inline(always)]
    pub fn ppe_source(&self, rho_num: f64, div: f64, dt: f64, inv_dt: f64, inv_dt2: f64) -> f64 {
        let rho0 = self.rest_density;
        let rho_star = match self.density {
            DensityOption::Summation => rho_num / self.lattice_sum,
            DensityOption::Continuity => rho0 * (1.0 - dt * div),
        };
        let drho = if self.is_interior(rho_num) {
            let cap = self.density_error_cap;
            ((rho0 - rho_star) / rho0).clamp(-cap, cap)
        } else {
            0.0
        };
        self.ppe_blend * drho * inv_dt2 + (1.0 - self.ppe_blend) * div * inv_dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The volume hold's stretch: none at the reference, upwards when the interior is denser,
    /// downwards when lighter, at rate error × dt / tau, the error bounded by the drift cap.
    #[test]
    fn volume_stretch_follows_the_density_error() {
        let scene = Scene::default().resolved().unwrap();
        let p = Parameters::new(&scene, &Lattice::new(&scene).unwrap());
        let (dt, r) = (5e-4, 1000.0);
        assert_eq!(p.volume_stretch(dt, r, r), 0.0);
        let up = p.volume_stretch(dt, 1.001 * r, r);
        assert!((up - 0.001 * dt / VOLUME_HOLD_TIME).abs() < 1e-15, "{up}");
        assert!(p.volume_stretch(dt, 0.999 * r, r) < 0.0);
        let capped = p.volume_stretch(dt, 1.5 * r, r);
        assert!(
            (capped - DRIFT_CAP * dt / VOLUME_HOLD_TIME).abs() < 1e-15,
            "{capped}"
        );
    }
}
