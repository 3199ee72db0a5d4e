//! Cell-list neighbour search (cell size 2h) and the per-step neighbour lists: fluid–fluid,
//! fluid–wall and wall–fluid, each with the kernel value W and gradient factor (1/r) dW/dr of
//! the pair computed once at build time and reused by every pass of the step (DESIGN §6).
//!
//! Lists have a fixed capacity per particle (grown and rebuilt on overflow), so a build never
//! allocates in the steady state and each particle's list is written by one thread only:
//! results are bit-identical whatever the thread count.

use crate::kernel::Wendland;
use rayon::prelude::*;

/// One neighbour: its index and the pair's kernel quantities, stored in f32 (16 bytes a pair,
/// so a step's lists stay in cache; sums are accumulated in f64).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Nb {
    /// Index of the neighbour (fluid or wall array, by list).
    pub j: u32,
    w: f32,
    f: f32,
    c: f32,
}

impl Nb {
    /// W(r_ij).
    #[inline]
    pub fn w(&self) -> f64 {
        self.w as f64
    }
    /// (1/r) dW/dr, so grad_i W_ij = x_ij * f.
    #[inline]
    pub fn f(&self) -> f64 {
        self.f as f64
    }
    /// Laplacian geometry factor -x_ij . grad_i W_ij / (r^2 + eta^2) > 0 (D4, D8).
    #[inline]
    pub fn c(&self) -> f64 {
        self.c as f64
    }
}

/// Compressed neighbour lists: particle i owns slots off[i]..off[i+1] (its candidate count)
/// of which the first count[i] are neighbours within the kernel support.
#[derive(Default)]
pub(crate) struct List {
    off: Vec<u32>,
    count: Vec<u32>,
    nb: Vec<Nb>,
}

impl List {
    /// Neighbours of particle i.
    #[inline]
    pub fn of(&self, i: usize) -> &[Nb] {
        let a = self.off[i] as usize;
        &self.nb[a..a + self.count[i] as usize]
    }
}

/// Raw pointer that may be shared across threads: each thread writes a disjoint range.
#[derive(Clone, Copy)]
struct SharedMut<T>(*mut T);
unsafe impl<T> Send for SharedMut<T> {}
unsafe impl<T> Sync for SharedMut<T> {}

impl<T> SharedMut<T> {
    /// The pointer (a method, so closures capture the whole Sync wrapper).
    fn get(&self) -> *mut T {
        self.0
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
    /// Coordinates in cell order, so that a row of cells is one contiguous run.
    sx: Vec<f64>,
    sz: Vec<f64>,
    fill: Vec<u32>,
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
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..nc]);
        self.sx.resize(x.len(), 0.0);
        self.sz.resize(x.len(), 0.0);
        for p in 0..x.len() {
            let c = self.cell[p] as usize;
            let k = self.fill[c] as usize;
            self.idx[k] = p as u32;
            self.sx[k] = x[p];
            self.sz[k] = z[p];
            self.fill[c] += 1;
        }
    }

    #[inline]
    fn coords(&self, x: f64, z: f64) -> (i64, i64) {
        (
            ((x - self.x0) * self.inv).floor() as i64,
            ((z - self.z0) * self.inv).floor() as i64,
        )
    }

    #[inline]
    fn cell_of(&self, x: f64, z: f64) -> usize {
        let (i, k) = self.coords(x, z);
        (k.clamp(0, self.nz as i64 - 1) as usize) * self.nx
            + i.clamp(0, self.nx as i64 - 1) as usize
    }

    /// Visit the particles of the 3x3 cells around (x, z) as (index, x, z), row by row.
    #[inline]
    fn for_near(&self, x: f64, z: f64, mut visit: impl FnMut(usize, f64, f64)) {
        let (ci, ck) = self.coords(x, z);
        for k in (ck - 1).max(0)..=(ck + 1).min(self.nz as i64 - 1) {
            let row = k as usize * self.nx;
            let i0 = (ci - 1).max(0) as usize;
            let i1 = (ci + 1).min(self.nx as i64 - 1);
            if i1 < i0 as i64 {
                continue;
            }
            let (a, b) = (
                self.start[row + i0] as usize,
                self.start[row + i1 as usize + 1] as usize,
            );
            for k in a..b {
                visit(self.idx[k] as usize, self.sx[k], self.sz[k]);
            }
        }
    }
}

/// All neighbour lists of one step, plus the grids they were found with.
#[derive(Default)]
pub(crate) struct Neighbours {
    fluid_grid: Grid,
    wall_grid: Grid,
    cand_ff: Cand,
    cand_fw: Cand,
    cand_wf: Cand,
    xc: Vec<f64>,
    zc: Vec<f64>,
    /// Fluid particle → fluid neighbours (self excluded).
    pub ff: List,
    /// Fluid particle → wall neighbours.
    pub fw: List,
    /// Wall particle → fluid neighbours.
    pub wf: List,
}

/// Candidate lists (Verlet lists): neighbours within 2h + skin, reused while no particle has
/// moved more than skin/2 since they were built. Gathered into fixed-capacity scratch, then
/// compressed (rare: only at a rebuild).
#[derive(Default)]
struct Cand {
    cap: usize,
    count: Vec<u32>,
    scratch: Vec<u32>,
    off: Vec<u32>,
    j: Vec<u32>,
}

impl Cand {
    fn new(n: usize, cap: usize) -> Cand {
        Cand {
            cap,
            count: vec![0; n],
            scratch: vec![0; n * cap],
            off: vec![0; n + 1],
            j: Vec::new(),
        }
    }
    #[inline]
    fn of(&self, i: usize) -> &[u32] {
        &self.j[self.off[i] as usize..self.off[i + 1] as usize]
    }
    fn compress(&mut self) {
        self.j.clear();
        for i in 0..self.count.len() {
            self.off[i] = self.j.len() as u32;
            self.j.extend_from_slice(
                &self.scratch[i * self.cap..i * self.cap + self.count[i] as usize],
            );
        }
        self.off[self.count.len()] = self.j.len() as u32;
    }
}

/// Fill candidate lists of the points (px, pz) from `grid` within radius `rc`; false on overflow.
fn gather(cand: &mut Cand, px: &[f64], pz: &[f64], grid: &Grid, rc: f64, skip_self: bool) -> bool {
    let rc2 = rc * rc;
    let cap = cand.cap;
    let overflow = std::sync::atomic::AtomicBool::new(false);
    cand.scratch
        .par_chunks_mut(cap)
        .zip(cand.count.par_iter_mut())
        .enumerate()
        .with_min_len(64)
        .for_each(|(i, (slots, count))| {
            let (xi, zi) = (px[i], pz[i]);
            let mut n = 0usize;
            grid.for_near(xi, zi, |j, xj, zj| {
                let dx = xi - xj;
                let dz = zi - zj;
                if dx * dx + dz * dz < rc2 && !(skip_self && j == i) {
                    if n < cap {
                        slots[n] = j as u32;
                    }
                    n += 1;
                }
            });
            if n > cap {
                overflow.store(true, std::sync::atomic::Ordering::Relaxed);
            }
            *count = n.min(cap) as u32;
        });
    let ok = !overflow.into_inner();
    if ok {
        cand.compress();
    }
    ok
}

/// Keep the candidates within the kernel support and store their pair quantities.
#[allow(clippy::too_many_arguments)]
fn refresh(
    list: &mut List,
    cand: &Cand,
    px: &[f64],
    pz: &[f64],
    qx: &[f64],
    qz: &[f64],
    kernel: &Wendland,
    eta2: f64,
) {
    let n = cand.count.len();
    if list.off.len() != n + 1 || list.off != cand.off {
        list.off.clone_from(&cand.off);
        list.count.resize(n, 0);
        list.nb.resize(cand.j.len(), Nb::default());
    }
    let r2max = kernel.support() * kernel.support();
    let slots = SharedMut(list.nb.as_mut_ptr());
    let off = &list.off;
    list.count
        .par_iter_mut()
        .enumerate()
        .with_min_len(64)
        .for_each(|(i, count)| {
            let (xi, zi) = (px[i], pz[i]);
            let base = off[i] as usize;
            let mut k = 0usize;
            for &j in cand.of(i) {
                let ju = j as usize;
                let dx = xi - qx[ju];
                let dz = zi - qz[ju];
                let r2 = dx * dx + dz * dz;
                if r2 < r2max {
                    let (w, f) = kernel.w_and_grad(r2.sqrt());
                    let nb = Nb {
                        j,
                        w: w as f32,
                        f: f as f32,
                        c: (-r2 * f / (r2 + eta2)) as f32,
                    };
                    // SAFETY: slots base..base + cand.of(i).len() belong to particle i alone, and
                    // k < cand.of(i).len() <= list.nb.len() - base.
                    unsafe { slots.get().add(base + k).write(nb) };
                    k += 1;
                }
            }
            *count = k as u32;
        });
}

/// Verlet skin as a fraction of the smoothing length.
const SKIN_H: f64 = 0.2;

impl Neighbours {
    /// Empty lists sized for `nf` fluid and `nw` wall particles, with the static wall grid.
    pub fn new(nf: usize, nw: usize, wx: &[f64], wz: &[f64], kernel: &Wendland) -> Neighbours {
        let mut wall_grid = Grid::default();
        let rc = kernel.support() * (1.0 + 0.5 * SKIN_H);
        if nw > 0 {
            wall_grid.build(wx, wz, rc);
        }
        Neighbours {
            fluid_grid: Grid::default(),
            wall_grid,
            cand_ff: Cand::new(nf, 48),
            cand_fw: Cand::new(nf, 32),
            cand_wf: Cand::new(nw, 32),
            ff: List::default(),
            fw: List::default(),
            wf: List::default(),
            xc: vec![f64::NAN; nf],
            zc: vec![f64::NAN; nf],
        }
    }

    /// Positions at which the candidate lists were last built (part of the solver state).
    pub fn candidate_positions(&self) -> (&[f64], &[f64]) {
        (&self.xc, &self.zc)
    }

    /// Rebuild the candidate lists at (xc, zc) (used after a state restore).
    pub fn rebuild_candidates(
        &mut self,
        xc: &[f64],
        zc: &[f64],
        wx: &[f64],
        wz: &[f64],
        kernel: &Wendland,
    ) {
        self.xc.copy_from_slice(xc);
        self.zc.copy_from_slice(zc);
        let rc = kernel.support() * (1.0 + 0.5 * SKIN_H);
        self.fluid_grid.build(xc, zc, rc);
        while !gather(&mut self.cand_ff, xc, zc, &self.fluid_grid, rc, true) {
            self.cand_ff = Cand::new(xc.len(), self.cand_ff.cap * 3 / 2);
        }
        if wx.is_empty() {
            return;
        }
        while !gather(&mut self.cand_fw, xc, zc, &self.wall_grid, rc, false) {
            self.cand_fw = Cand::new(xc.len(), self.cand_fw.cap * 3 / 2);
        }
        while !gather(&mut self.cand_wf, wx, wz, &self.fluid_grid, rc, false) {
            self.cand_wf = Cand::new(wx.len(), self.cand_wf.cap * 3 / 2);
        }
    }

    /// Lists at fluid positions (x, z); walls (wx, wz) are fixed. Candidates are rebuilt only when
    /// a particle has moved more than skin/2 since their build.
    pub fn build(
        &mut self,
        x: &[f64],
        z: &[f64],
        wx: &[f64],
        wz: &[f64],
        kernel: &Wendland,
        eta2: f64,
    ) {
        let half_skin = 0.5 * SKIN_H * kernel.h;
        let lim2 = half_skin * half_skin;
        let moved = x
            .iter()
            .zip(z)
            .zip(self.xc.iter().zip(&self.zc))
            .any(|((x, z), (xc, zc))| {
                let (dx, dz) = (x - xc, z - zc);
                let d2 = dx * dx + dz * dz;
                d2 > lim2 || d2.is_nan()
            });
        if moved {
            self.rebuild_candidates(x, z, wx, wz, kernel);
        }
        refresh(&mut self.ff, &self.cand_ff, x, z, x, z, kernel, eta2);
        if !wx.is_empty() {
            refresh(&mut self.fw, &self.cand_fw, x, z, wx, wz, kernel, eta2);
            refresh(&mut self.wf, &self.cand_wf, wx, wz, x, z, kernel, eta2);
        }
    }
}
