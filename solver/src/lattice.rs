//! Initial particle lattice of the tank (DESIGN §3): fluid at rest on a square-ish lattice,
//! wall (dummy) particles in `layers` rows outside the walls (D11), the lid only with a ceiling.

use crate::scene::Scene;

/// Particle positions and wall normals of a freshly built tank.
pub(crate) struct Lattice {
    /// Horizontal lattice spacing L / nx (m).
    pub dx: f64,
    /// Vertical lattice spacing h / nz (m).
    pub dz: f64,
    /// Fluid particle positions.
    pub fluid: Vec<[f64; 2]>,
    /// Wall particle positions.
    pub wall: Vec<[f64; 2]>,
    /// Unit wall normals, pointing into the fluid.
    pub normal: Vec<[f64; 2]>,
}

impl Lattice {
    /// Build the lattice. nx = round(L/dp), nz = round(h/dp): the spacings are stretched by at
    /// most half a spacing over the tank so that walls close exactly (no corner gaps) and the
    /// fluid mass is exactly rho L h per unit breadth.
    pub fn new(scene: &Scene) -> Lattice {
        let t = &scene.tank;
        let dp = scene.numerics.dp;
        let nx = (t.length / dp).round().max(1.0) as i64;
        let nz = (t.depth / dp).round().max(1.0) as i64;
        let dx = t.length / nx as f64;
        let dz = t.depth / nz as f64;
        let layers = scene.walls.layers as i64;
        let nfx = scene
            .initial
            .column_length
            .map_or(nx, |c| ((c / dx).round() as i64).clamp(1, nx));
        // column by column (x-major): a particle's neighbours are within a few columns of
        // nz indices, and the solver's two thread blocks (`crate::blocks`) are the left and the
        // right half of the liquid, which carry the same work (row by row, the lower block held
        // the wall pairs of the floor and the upper one the free surface with fewer neighbours)
        let mut fluid = Vec::with_capacity((nfx * nz) as usize);
        for i in 0..nfx {
            for k in 0..nz {
                fluid.push([(i as f64 + 0.5) * dx, (k as f64 + 0.5) * dz]);
            }
        }
        // wall rows above the floor up to the wall top H
        let nzw = ((t.height / dz) - 1e-9).ceil() as i64;
        let mut wall = Vec::new();
        for k in 0..layers {
            for i in -layers..nx + layers {
                wall.push([(i as f64 + 0.5) * dx, -(k as f64 + 0.5) * dz]);
            }
        }
        for j in 0..nzw {
            let z = (j as f64 + 0.5) * dz;
            if t.ceiling && z >= t.height {
                break;
            }
            for k in 0..layers {
                wall.push([-(k as f64 + 0.5) * dx, z]);
                wall.push([t.length + (k as f64 + 0.5) * dx, z]);
            }
        }
        if t.ceiling {
            for k in 0..layers {
                for i in -layers..nx + layers {
                    wall.push([(i as f64 + 0.5) * dx, t.height + (k as f64 + 0.5) * dz]);
                }
            }
        }
        // column by column too, for the same balance of the wall loops' two blocks
        wall.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        let normal = wall
            .iter()
            .map(|&[x, z]| {
                let mut n = [0.0f64, 0.0];
                if x < 0.0 {
                    n[0] += 1.0;
                }
                if x > t.length {
                    n[0] -= 1.0;
                }
                if z < 0.0 {
                    n[1] += 1.0;
                }
                if t.ceiling && z > t.height {
                    n[1] -= 1.0;
                }
                let l = (n[0] * n[0] + n[1] * n[1]).sqrt();
                [n[0] / l, n[1] / l]
            })
            .collect();
        Lattice {
            dx,
            dz,
            fluid,
            wall,
            normal,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t3_has_2346_fluid_particles_and_no_lid() {
        let s = Scene::default();
        let l = Lattice::new(&s);
        assert_eq!(l.fluid.len(), 2346);
        assert!(l.wall.iter().all(|w| w[1] < s.tank.height));
        let mut c = s.clone();
        c.tank.ceiling = true;
        let lc = Lattice::new(&c);
        assert!(lc.wall.len() > l.wall.len());
        assert!(lc.wall.iter().any(|w| w[1] > c.tank.height));
    }
}
