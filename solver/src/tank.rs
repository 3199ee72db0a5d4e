//! What passes between the tank and the liquid: the tank's base acceleration (the solver's
//! input) and the liquid's force on the tank (its output), docs/model.md#frame-notation-units.

/// Absolute acceleration of the tank (m/s2): ax along L, az up (gravity excluded).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaseAccel {
    /// Horizontal acceleration (m/s2).
    pub ax: f64,
    /// Vertical acceleration (m/s2), up positive.
    pub az: f64,
}

/// Force of the liquid on the tank (N), already multiplied by the breadth b.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Horizontal component (N).
    pub fx: f64,
    /// Vertical component (N), up positive: -rho g h L b at rest.
    pub fz: f64,
}

/// Both estimates of the tank force of the last step (docs/model.md#d13-tank-force).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct TankForces {
    /// From the change of the fluid's momentum (N).
    pub momentum: Force,
    /// From the fluid–wall pair pressure forces plus the screen reactions (N).
    pub walls: Force,
}

impl TankForces {
    /// Both estimates of the liquid at rest: Fx = 0, Fz = −`weight` (N).
    pub fn at_rest(weight: f64) -> TankForces {
        let rest = Force {
            fx: 0.0,
            fz: -weight,
        };
        TankForces {
            momentum: rest,
            walls: rest,
        }
    }
}
