//! The passes of one explicit ISPH time step (docs/model.md#one-time-step), each over all
//! particles in parallel, in this order for a step of size dt with base acceleration a:
//!
//! 1. screens ([`crate::screens`], only with screens): ghost velocities and Morison forces,
//!    their reaction on the fluid; beside them the viscous sums of step 2 over the pairs;
//! 2. [`predict`]: `u* = u + dt (nu lap u + g - a + f_screen/m)`, `x* = x + dt u*`
//!    (docs/model.md#d5-prediction);
//! 3. neighbour lists at x* (module `neighbours`: W and grad W computed once per pair; the
//!    fluid–fluid sums of steps 2, 5 and 7 visit each pair once, `Neighbours::scatter_ff`);
//! 4. [`walls`]: free-slip wall velocity from u* and wall pressure from P^n
//!    (docs/model.md#d11-walls); beside it the pair sums of step 5;
//! 5. [`pressure`]: one fused fluid pass — free-surface density, divergence of u*, intermediate
//!    density, blended PPE source and one explicit Jacobi update (docs/model.md#d6-intermediate-density
//!    to docs/model.md#d9-free-surface);
//! 6. [`walls`] again: wall pressure from P^{n+1}, beside it the pair sums of step 7 (steps 5–6
//!    are the converged pressure step of module `ppe` instead under scene
//!    `numerics.pressure = "converged"`, and step 4 and the pair sums of step 7 run alone);
//! 7. [`correct`]: u^{n+1} with the symmetric pressure gradient, wall pair forces
//!    (docs/model.md#d10-correction-and-position-update, docs/model.md#d13-tank-force);
//! 8. [`finish`]: `x^{n+1} = x^n + dt (u^n + u^{n+1})/2`, containment
//!    ([`crate::containment`]), tank forces, time-step limit, and at the last step of a call of
//!    `Solver::advance` what [`handoff`] hands on to the next call and the probes; then, with the
//!    converged scheme, particle shifting (module `ppe`).
//!
//! Effects a scene does not have cost nothing: the passes that an effect changes are compiled
//! once with it and once without (const parameters), and the step picks its variant once.

pub(crate) mod correct;
pub(crate) mod finish;
pub(crate) mod handoff;
pub(crate) mod predict;
pub(crate) mod pressure;
pub(crate) mod walls;

/// Body force per unit mass in the tank frame, g − a (m/s2): (−ax, −g − az).
#[derive(Clone, Copy, Debug)]
pub(crate) struct BodyForce {
    /// Horizontal component (m/s2).
    pub x: f64,
    /// Vertical component (m/s2).
    pub z: f64,
}
