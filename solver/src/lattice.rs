//! Initial particle lattice of the tank (docs/model.md#start-lattice): fluid at rest on a
//! square-ish lattice, wall (dummy) particles in `layers` rows outside the walls
//! (docs/model.md#d11-walls), the lid only with a ceiling.

use crate::memory::{self, OutOfMemory};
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

/// Sizes of a tank's lattice, as f64 so that any scene (validated or not) can be sized without
/// overflow: [`Lattice::new`] builds exactly [`Dims::n_fluid`] fluid and [`Dims::n_wall`] wall
/// particles.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Dims {
    /// Lattice columns over L and rows over the depth h.
    pub nx: f64,
    pub nz: f64,
    /// Horizontal and vertical spacings (m).
    pub dx: f64,
    pub dz: f64,
    /// Fluid columns (all nx, or the dam-break column's).
    pub nfx: f64,
    /// Rows of side-wall particles (up to the wall top H, below the lid with a ceiling).
    pub side_rows: f64,
    /// Wall layers.
    pub layers: f64,
    /// The tank has a lid.
    pub lid: bool,
}

impl Dims {
    /// nx = round(L/dp), nz = round(h/dp) (at least 1).
    pub fn of(scene: &Scene) -> Dims {
        let t = &scene.tank;
        let dp = scene.numerics.dp;
        let nx = (t.length / dp).round().max(1.0);
        let nz = (t.depth / dp).round().max(1.0);
        let dx = t.length / nx;
        let dz = t.depth / nz;
        let nfx = scene
            .initial
            .column_length
            .map_or(nx, |c| (c / dx).round().clamp(1.0, nx));
        let nzw = ((t.height / dz) - 1e-9).ceil().max(0.0);
        // under a lid only the rows below H: all but possibly the last (see `Lattice::new`)
        let last_above = t.ceiling && nzw >= 1.0 && (nzw - 1.0 + 0.5) * dz >= t.height;
        Dims {
            nx,
            nz,
            dx,
            dz,
            nfx,
            side_rows: nzw - last_above as u8 as f64,
            layers: scene.walls.layers as f64,
            lid: t.ceiling,
        }
    }

    /// Number of fluid particles.
    pub fn n_fluid(&self) -> f64 {
        self.nfx * self.nz
    }

    /// Number of wall particles: the floor (and the lid), each `layers` rows of nx + 2 layers,
    /// and `layers` columns on either side up to the wall top.
    pub fn n_wall(&self) -> f64 {
        let floor = self.layers * (self.nx + 2.0 * self.layers);
        floor * (1.0 + self.lid as u8 as f64) + 2.0 * self.layers * self.side_rows
    }
}

impl Lattice {
    /// Build the lattice. nx = round(L/dp), nz = round(h/dp): the spacings are stretched by at
    /// most half a spacing over the tank so that walls close exactly (no corner gaps) and the
    /// fluid mass is exactly rho L h per unit breadth. The arrays are allocated fallibly.
    pub fn new(scene: &Scene) -> Result<Lattice, OutOfMemory> {
        let t = &scene.tank;
        let d = Dims::of(scene);
        let (nx, nz, dx, dz) = (d.nx as i64, d.nz as i64, d.dx, d.dz);
        let layers = scene.walls.layers as i64;
        let nfx = d.nfx as i64;
        // column by column (x-major): a particle's neighbours are within a few columns of
        // nz indices, and the solver's two thread blocks (`crate::blocks`) are the left and the
        // right half of the liquid, which carry the same work (row by row, the lower block held
        // the wall pairs of the floor and the upper one the free surface with fewer neighbours)
        let mut fluid = Vec::new();
        memory::reserve(&mut fluid, d.n_fluid() as usize, "the fluid lattice")?;
        for i in 0..nfx {
            for k in 0..nz {
                fluid.push([(i as f64 + 0.5) * dx, (k as f64 + 0.5) * dz]);
            }
        }
        // wall rows above the floor up to the wall top H
        let nzw = ((t.height / dz) - 1e-9).ceil() as i64;
        let mut wall = Vec::new();
        memory::reserve(&mut wall, d.n_wall() as usize, "the wall lattice")?;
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
        let normals = wall.iter().map(|&[x, z]| {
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
        });
        let normal = memory::collect(normals, "the wall normals")?;
        Ok(Lattice {
            dx,
            dz,
            fluid,
            wall,
            normal,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t3_has_2346_fluid_particles_and_no_lid() {
        let s = Scene::default();
        let l = Lattice::new(&s).unwrap();
        assert_eq!(l.fluid.len(), 2346);
        assert!(l.wall.iter().all(|w| w[1] < s.tank.height));
        let mut c = s.clone();
        c.tank.ceiling = true;
        let lc = Lattice::new(&c).unwrap();
        assert!(lc.wall.len() > l.wall.len());
        assert!(lc.wall.iter().any(|w| w[1] > c.tank.height));
    }

    /// The sizes validation bounds (`Dims`) are the sizes the lattice has, with and without a
    /// lid, a dam-break column, and a wall top on or just off a row of the lattice.
    #[test]
    fn dims_count_the_particles_the_lattice_builds() {
        let mut scenes = Vec::new();
        for ceiling in [false, true] {
            for height in [0.42, 0.3, 0.119 + 0.007 * 10.0, 0.2 + 1e-12] {
                for layers in [3, 4] {
                    let mut s = Scene::default();
                    s.tank.ceiling = ceiling;
                    s.tank.height = height;
                    s.walls.layers = layers;
                    scenes.push(s.clone());
                    s.initial.column_length = Some(0.3);
                    s.numerics.dp = 0.011;
                    scenes.push(s);
                }
            }
        }
        for s in scenes {
            let (d, l) = (Dims::of(&s), Lattice::new(&s).unwrap());
            assert_eq!(d.n_fluid(), l.fluid.len() as f64, "{:?}", s.tank);
            assert_eq!(d.n_wall(), l.wall.len() as f64, "{:?}", s.tank);
        }
    }
}
