//! Containment of the fluid particles (docs/model.md#d15-containment): reflection of a particle
//! found outside the tank back inside, the lid (ceiling) it reflects from, and the margin past
//! which a particle that escaped is lost for good.

use crate::scene::Scene;

/// The containment measures of a scene.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Containment {
    /// Reflect fluid particles found outside the tank (scene `containment.reflection`).
    pub reflection: bool,
    /// The tank has a lid at z = H (scene `tank.ceiling`).
    pub ceiling: bool,
    /// Interior length L of the tank (m).
    length: f64,
    /// Wall height H of the tank (m).
    height: f64,
    /// Distance beyond the tank walls (m) past which a fluid particle is lost: the wall layers
    /// plus one kernel support, so it no longer interacts with anything.
    pub lost_margin: f64,
}

impl Containment {
    /// The containment of a scene whose fluid kernel reaches `support` (m).
    pub fn new(scene: &Scene, support: f64) -> Containment {
        Containment {
            reflection: scene.containment.reflection,
            ceiling: scene.tank.ceiling,
            length: scene.tank.length,
            height: scene.tank.height,
            lost_margin: scene.walls.layers as f64 * scene.numerics.dp + support,
        }
    }

    /// Height of the lid (m): H with a ceiling, infinite for an open tank.
    pub fn ceiling_height(&self) -> f64 {
        if self.ceiling {
            self.height
        } else {
            f64::INFINITY
        }
    }

    /// Whether a fluid particle at (x, z) has left the tank past its wall layers (only
    /// possible without reflection, or through an open top and down outside a wall).
    #[inline]
    pub fn is_lost(&self, x: f64, z: f64) -> bool {
        let d = self.lost_margin;
        x < -d || x > self.length + d || z < -d || (self.ceiling && z > self.height + d)
    }

    /// Reflect a particle that would end the step at (x, z) outside the tank: mirrored position
    /// (at most half the tank back), normal velocity (u, w) turned inwards. True when it was
    /// outside.
    #[inline]
    pub fn reflect(&self, x: &mut f64, z: &mut f64, u: &mut f64, w: &mut f64) -> bool {
        let (l, hh) = (self.length, self.height);
        let mut hit = false;
        if *x < 0.0 {
            *x = (-*x).min(0.5 * l);
            *u = u.abs();
            hit = true;
        } else if *x > l {
            *x = (2.0 * l - *x).max(0.5 * l);
            *u = -u.abs();
            hit = true;
        }
        if *z < 0.0 {
            *z = (-*z).min(0.5 * hh);
            *w = w.abs();
            hit = true;
        } else if self.ceiling && *z > hh {
            *z = (2.0 * hh - *z).max(0.5 * hh);
            *w = -w.abs();
            hit = true;
        }
        hit
    }
}
