//! A scene's linear equivalent mechanical model (Tait 2008; docs/model.md, thesis eq. 2.24,
//! 5.13–5.22): the [`RectTank`] with the scene's dimensions, liquid, screens and Cl, and its
//! first sloshing frequency.

use tld_cosim::mech::RectTank;
use tld_solver::Scene;

/// The linear mechanical model of the scene's tank: dimensions, liquid, screen positions and Cl.
/// The model takes one Cl for all screens: the mean of the scene's (they are equal in every
/// Table 2.1 configuration).
pub fn tank_model(scene: &Scene) -> RectTank {
    let t = &scene.tank;
    let cl = if scene.screens.is_empty() {
        0.0
    } else {
        scene.screens.iter().map(|s| s.cl).sum::<f64>() / scene.screens.len() as f64
    };
    RectTank {
        l: t.length,
        b: t.breadth,
        h: t.depth,
        rho: scene.liquid.rho,
        g: scene.liquid.g,
        nu: scene.liquid.nu,
        screens: scene.screens.iter().map(|s| s.x).collect(),
        cl,
        side_walls: false,
    }
}

/// Linear natural frequency of the scene's first sloshing mode, eq. 2.24
/// ([`tld_cosim::mech::natural_frequency`]), rad/s.
pub fn omega1(scene: &Scene) -> f64 {
    tld_cosim::mech::natural_frequency(1, scene.tank.length, scene.tank.depth, scene.liquid.g)
}
