//! Cell-list neighbour search (cell size 2h) and the per-step neighbour lists: fluid–fluid,
//! fluid–wall and wall–fluid, each with the kernel value W and gradient factor (1/r) dW/dr of
//! the pair computed once at build time and reused by every pass of the step (DESIGN §6).
//!
//! Lists have a fixed capacity per particle (grown and rebuilt on overflow), so a build never
//! allocates in the steady state and each particle's list is written by one thread only:
//! results are bit-identical whatever the thread count.

use crate::kernel::Wendland;
use rayon::prelude::*;

/// One neighbour: its index and the pair's kernel value and gradient factor.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Nb {
    /// Index of the neighbour (fluid or wall array, by list).
    pub j: u32,
    /// W(r_ij).
    pub w: f64,
    /// (1/r) dW/dr, so grad_i W_ij = x_ij * f.
    pub f: f64,
}

/// Fixed-capacity neighbour lists of a set of particles.
#[derive(Default)]
pub(crate) struct List {
    pub cap: usize,
    pub count: Vec<u32>,
    pub nb: Vec<Nb>,
}

impl List {
    fn new(n: usize, cap: usize) -> List {
        List { cap, count: vec![0; n], nb: vec![Nb::default(); n * cap] }
    }
    /// Neighbours of particle i.
    #[inline]
    pub fn of(&self, i: usize) -> &[Nb] {
        &self.nb[i * self.cap..i * self.cap + self.count[i] as usize]
    }
}

/// Uniform grid over a bounding box with counting-sorted particle indices.
#[derive(Default)]
struct Grid {
    x0: f64,
    z0: f64,
    inv: f64,
    nx: usize,
    nz: usize,
    start: Vec<u32>,
    idx: Vec<u32>,
    cell: Vec<u32>,
}

impl Grid {
    fn build(&mut self, x: &[f64], z: &[f64], cell_size: f64) {
        let (mut xmin, mut xmax, mut zmin, mut zmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (&a, &b) in x.iter().zip(z) {
            xmin = xmin.min(a);
            xmax = xmax.max(a);
            zmin = zmin.min(b);
            zmax = zmax.max(b);
        }
        self.x0 = xmin - cell_size;
        self.z0 = zmin - cell_size;
        self.inv = 1.0 / cell_size;
        self.nx = ((xmax - self.x0) * self.inv) as usize + 2;
        self.nz = ((zmax - self.z0) * self.inv) as usize + 2;
        let nc = self.nx * self.nz;
        self.start.clear();
        self.start.resize(nc + 1, 0);
        self.cell.resize(x.len(), 0);
        self.idx.resize(x.len(), 0);
        for p in 0..x.len() {
            let c = self.cell_of(x[p], z[p]);
            self.cell[p] = c as u32;
            self.start[c + 1] += 1;
        }
        for c in 0..nc {
            self.start[c + 1] += self.start[c];
        }
        // stable scatter (deterministic order within a cell)
        let mut fill: Vec<u32> = self.start[..nc].to_vec();
        for p in 0..x.len() {
            let c = self.cell[p] as usize;
            self.idx[fill[c] as usize] = p as u32;
            fill[c] += 1;
        }
    }

    #[inline]
    fn coords(&self, x: f64, z: f64) -> (i64, i64) {
        (((x - self.x0) * self.inv).floor() as i64, ((z - self.z0) * self.inv).floor() as i64)
    }

    #[inline]
    fn cell_of(&self, x: f64, z: f64) -> usize {
        let (i, k) = self.coords(x, z);
        (k.clamp(0, self.nz as i64 - 1) as usize) * self.nx + i.clamp(0, self.nx as i64 - 1) as usize
    }

    /// Visit the particles of the 3x3 cells around (x, z).
    #[inline]
    fn for_near(&self, x: f64, z: f64, mut visit: impl FnMut(usize)) {
        let (ci, ck) = self.coords(x, z);
        for k in (ck - 1).max(0)..=(ck + 1).min(self.nz as i64 - 1) {
            let row = k as usize * self.nx;
            let i0 = (ci - 1).max(0) as usize;
            let i1 = (ci + 1).min(self.nx as i64 - 1);
            if i1 < i0 as i64 {
                continue;
            }
            let (a, b) = (self.start[row + i0] as usize, self.start[row + i1 as usize + 1] as usize);
            for &p in &self.idx[a..b] {
                visit(p as usize);
            }
        }
    }
}

/// All neighbour lists of one step, plus the grids they were found with.
#[derive(Default)]
pub(crate) struct Neighbours {
    fluid_grid: Grid,
    wall_grid: Grid,
    /// Fluid particle → fluid neighbours (self excluded).
    pub ff: List,
    /// Fluid particle → wall neighbours.
    pub fw: List,
    /// Wall particle → fluid neighbours.
    pub wf: List,
}

fn fill(
    list: &mut List,
    px: &[f64],
    pz: &[f64],
    grid: &Grid,
    qx: &[f64],
    qz: &[f64],
    kernel: &Wendland,
    skip_self: bool,
) -> bool {
    let r2max = kernel.support() * kernel.support();
    let cap = list.cap;
    let overflow = std::sync::atomic::AtomicBool::new(false);
    list.nb
        .par_chunks_mut(cap)
        .zip(list.count.par_iter_mut())
        .enumerate()
        .with_min_len(64)
        .for_each(|(i, (slots, count))| {
            let (xi, zi) = (px[i], pz[i]);
            let mut n = 0usize;
            grid.for_near(xi, zi, |j| {
                if skip_self && j == i {
                    return;
                }
                let dx = xi - qx[j];
                let dz = zi - qz[j];
                let r2 = dx * dx + dz * dz;
                if r2 < r2max {
                    if n < cap {
                        let (w, f) = kernel.w_and_grad(r2.sqrt());
                        slots[n] = Nb { j: j as u32, w, f };
                    }
                    n += 1;
                }
            });
            if n > cap {
                overflow.store(true, std::sync::atomic::Ordering::Relaxed);
            }
            *count = n.min(cap) as u32;
        });
    !overflow.into_inner()
}

impl Neighbours {
    /// Empty lists sized for `nf` fluid and `nw` wall particles, with the static wall grid.
    pub fn new(nf: usize, nw: usize, wx: &[f64], wz: &[f64], kernel: &Wendland) -> Neighbours {
        let mut wall_grid = Grid::default();
        if nw > 0 {
            wall_grid.build(wx, wz, kernel.support());
        }
        Neighbours { fluid_grid: Grid::default(), wall_grid, ff: List::new(nf, 40), fw: List::new(nf, 24), wf: List::new(nw, 24) }
    }

    /// Rebuild every list at fluid positions (x, z); walls (wx, wz) are fixed.
    pub fn build(&mut self, x: &[f64], z: &[f64], wx: &[f64], wz: &[f64], kernel: &Wendland) {
        self.fluid_grid.build(x, z, kernel.support());
        while !fill(&mut self.ff, x, z, &self.fluid_grid, x, z, kernel, true) {
            self.ff = List::new(x.len(), self.ff.cap * 3 / 2);
        }
        if wx.is_empty() {
            return;
        }
        while !fill(&mut self.fw, x, z, &self.wall_grid, wx, wz, kernel, false) {
            self.fw = List::new(x.len(), self.fw.cap * 3 / 2);
        }
        while !fill(&mut self.wf, wx, wz, &self.fluid_grid, x, z, kernel, false) {
            self.wf = List::new(wx.len(), self.wf.cap * 3 / 2);
        }
    }
}
