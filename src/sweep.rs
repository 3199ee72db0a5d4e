//! The frequency-sweep experiment of thesis §2.4 (docs/validation.md V5/V6; `tld sweep`,
//! `tld mech`, `tld compare`) and the linear equivalent mechanical model beside it (Tait 2008;
//! thesis eq. 5.13–5.22; docs/model.md).
//!
//! **Excitation.** Base displacement `X(t) = X0 sin(ω t)` with `ω = β ω1` (eq. 2.24–2.26). The solver
//! works in the tank frame, so the liquid feels `ax = −X0 ω² sin(ω t)`, which starts at zero: no
//! acceleration jump. The liquid starts at rest *relative to the tank*; the initial base velocity
//! `X0 ω` is a uniform (Galilean) translation of tank and liquid together and has no effect in the
//! tank frame — so there is no velocity jump either ([`Harmonic::base_displacement`], the same as
//! `tld_cosim::SineBase` with `ramp_cycles = 0`).
//!
//! **Sign convention** (docs/fmu.md): `Fx` is the force of the liquid on the tank, x from the left
//! wall to the right wall; a rigid liquid gives `Fx = −m_w ax`. The normalised water force is
//! `Fx/(m_w ω² X0)` and the sloshing force (eq. 2.27) is the water force minus the rigid-liquid
//! inertia, `F_s = Fx − (−m_w ax) = Fx + m_w ax`, normalised the same way.
//!
//! **Steady state.** Per-cycle maxima and minima (cycles counted from t = 0) of the wave height at
//! `0.05 L` (D14 probe), the normalised water force and the sloshing force, averaged over the
//! complete cycles of the last `steady` fraction of the run (`tld_cosim::post::sweep_point`),
//! optionally after a zero-phase 2nd-order Butterworth low-pass (5 Hz in the thesis, §2.4).

use crate::mechanical::{omega1, tank_model};
use crate::plot::{self, Panel, Series};
use crate::table::Table;
use indicatif::ProgressBar;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use tld_cosim::excitation::{Harmonic, Signal};
use tld_cosim::mech::{FreqPoint, RectTank};
use tld_cosim::post;
use tld_solver::{BaseAccel, Scene, ThreadPolicy};

/// Column headers shared by the SPH sweep CSV and the mechanical-model CSV (so `tld compare` can
/// pair them by name). Wave heights over the still depth h, forces over `m_w ω² X0` (eq. 2.27).
pub const CURVE_COLUMNS: [&str; 8] = [
    "beta [1]",
    "omega [rad/s]",
    "eta_max/h [1]",
    "eta_min/h [1]",
    "Fw_max/(mw w^2 X0) [1]",
    "Fw_min/(mw w^2 X0) [1]",
    "Fs_max/(mw w^2 X0) [1]",
    "Fs_min/(mw w^2 X0) [1]",
];

/// Extra columns of the SPH sweep CSV after [`CURVE_COLUMNS`].
pub const SWEEP_EXTRA: [&str; 4] = [
    "fluid_inside_min [1]",
    "cycles_averaged [1]",
    "dp [m]",
    "wall [s]",
];

/// Wave-height probe position of the sweep, as a fraction of L (thesis §2.4: 0.05 L).
pub const PROBE_X: f64 = 0.05;

/// Settings of one sweep frequency.
#[derive(Clone, Debug)]
pub struct PointOptions {
    /// Base displacement amplitude X0, m.
    pub x0: f64,
    /// Simulated duration per frequency, s (thesis: 120 s).
    pub duration: f64,
    /// Low-pass cut-off applied to wave height and forces before peak picking, Hz (None = raw).
    pub lowpass: Option<f64>,
    /// Sampling interval of the recorded history, s.
    pub output_dt: f64,
    /// Fraction of the run (at its end) whose complete cycles are averaged.
    pub steady: f64,
    /// Keep the time history (t, ax, Fx, F_s, eta, per-screen forces) in the result.
    pub keep_history: bool,
}

impl Default for PointOptions {
    fn default() -> Self {
        Self {
            x0: 0.0025 * 0.966,
            duration: 120.0,
            lowpass: Some(5.0),
            output_dt: 0.01,
            steady: 0.5,
            keep_history: false,
        }
    }
}

/// Result of one sweep frequency.
pub struct PointResult {
    /// Frequency ratio β = ω/ω1 (eq. 2.26).
    pub beta: f64,
    /// Excitation circular frequency ω, rad/s.
    pub omega: f64,
    /// Steady-state per-cycle peak averages (wave height in m, forces normalised by `m_w ω² X0`).
    pub point: post::SweepPoint,
    /// Still depth h, m (to normalise the wave heights).
    pub depth: f64,
    /// Smallest fraction of fluid particles inside the tank over the run (1 = none escaped).
    pub fluid_inside_min: f64,
    /// Number of complete cycles averaged.
    pub cycles: usize,
    /// Wall time of this frequency, s.
    pub wall: f64,
    /// The sampled history, if asked for: `t [s], ax [m/s2], Fx [N], Fs [N], eta [m]`, then one
    /// `F_screen k [N]` column per screen (force of screen k on the tank, D12).
    pub history: Option<Table>,
}

impl PointResult {
    /// The [`CURVE_COLUMNS`] + [`SWEEP_EXTRA`] row of this point.
    pub fn row(&self, dp: f64) -> Vec<f64> {
        let p = &self.point;
        vec![
            self.beta,
            self.omega,
            p.eta_max / self.depth,
            p.eta_min / self.depth,
            p.force_max,
            p.force_min,
            p.slosh_max,
            p.slosh_min,
            self.fluid_inside_min,
            self.cycles as f64,
            dp,
            self.wall,
        ]
    }
}

/// Simulate one frequency `ω = β ω1` of the sweep (module doc: excitation, sign, steady state) with
/// its own [`Solver`](tld_solver::Solver); `pb` advances by simulated milliseconds.
pub fn run_point(
    scene: &Scene,
    beta: f64,
    opt: &PointOptions,
    pb: Option<&ProgressBar>,
) -> Result<PointResult, String> {
    run_point_with(scene, beta, opt, pb, None)
}

/// [`run_point`] with the solver's steps under `threads` (None: the solver's default).
fn run_point_with(
    scene: &Scene,
    beta: f64,
    opt: &PointOptions,
    pb: Option<&ProgressBar>,
    threads: Option<ThreadPolicy>,
) -> Result<PointResult, String> {
    let t_wall = std::time::Instant::now();
    let mut s = crate::start::solver(scene, |l| match pb {
        Some(pb) => crate::progress::say(pb, l),
        None => eprintln!("{l}"),
    })?;
    if let Some(p) = threads {
        s.set_thread_policy(p);
    }
    let omega = beta * omega1(scene);
    let base = Harmonic::base_displacement(opt.x0, omega);
    let xp = PROBE_X * scene.tank.length;
    let m_w = s.liquid_mass();
    let dt = s.dt();
    let per_out = (opt.output_dt / dt).round().max(1.0) as u64;
    let nsteps = (opt.duration / dt).round() as u64;
    let ns = s.n_screen().min(scene.screens.len());
    let (mut t, mut ax, mut fx, mut eta) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut screens: Vec<Vec<f64>> = vec![Vec::new(); scene.screens.len()];
    let mut inside_min: f64 = 1.0;
    let mut last_pos = 0u64;
    for k in 0..nsteps {
        let a = BaseAccel {
            ax: base.value(s.time()),
            az: 0.0,
        };
        s.step(dt, a)
            .map_err(|e| format!("beta = {beta:.4}, t = {:.3} s: {e}", s.time()))?;
        if (k + 1) % per_out == 0 {
            let time = s.time();
            t.push(time);
            // the acceleration at the sampled instant (the force is the response at the step's end)
            ax.push(base.value(time));
            fx.push(s.force().fx);
            eta.push(s.elevation_at(xp));
            if opt.keep_history && ns > 0 {
                for (col, f) in screens.iter_mut().zip(s.screen_forces()) {
                    col.push(f);
                }
            }
            inside_min = inside_min.min(s.fluid_inside());
            if let Some(pb) = pb {
                let pos = (time * 1000.0) as u64;
                pb.inc(pos - last_pos);
                last_pos = pos;
            }
        }
    }
    let fs = 1.0 / (per_out as f64 * dt);
    let (eta_f, fx_f, ax_f) = match opt.lowpass {
        Some(fc) if fc > 0.0 && fc < 0.5 * fs => (
            post::lowpass(&eta, fs, fc),
            post::lowpass(&fx, fs, fc),
            post::lowpass(&ax, fs, fc),
        ),
        _ => (eta.clone(), fx.clone(), ax.clone()),
    };
    let period = 2.0 * PI / omega;
    let cycles = ((opt.steady.clamp(0.0, 1.0) * opt.duration / period).floor() as usize).max(1);
    let point = post::sweep_point(&t, &eta_f, &fx_f, &ax_f, m_w, opt.x0, omega, cycles);
    let history = opt.keep_history.then(|| {
        let mut header: Vec<String> = ["t [s]", "ax [m/s2]", "Fx [N]", "Fs [N]", "eta@0.05L [m]"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        header.extend((0..screens.len()).map(|k| format!("F_screen{} [N]", k + 1)));
        let mut tab = Table {
            header,
            rows: Vec::with_capacity(t.len()),
        };
        for i in 0..t.len() {
            let mut row = vec![t[i], ax[i], fx[i], fx[i] + m_w * ax[i], eta[i]];
            row.extend(
                screens
                    .iter()
                    .map(|c| c.get(i).copied().unwrap_or(f64::NAN)),
            );
            tab.push(row);
        }
        tab
    });
    Ok(PointResult {
        beta,
        omega,
        point,
        depth: scene.tank.depth,
        fluid_inside_min: inside_min,
        cycles,
        wall: t_wall.elapsed().as_secs_f64(),
        history,
    })
}

/// Run every β in parallel (rayon `par_iter`, each frequency its own [`Solver`](tld_solver::Solver); the solver's own
/// rayon loops nest inside), with one progress bar over all simulated seconds. Results in β order.
///
/// With at least as many frequencies as threads each solver steps on one thread
/// ([`ThreadPolicy::One`]): independent cases on one core each simulate more seconds per wall
/// second than one case on every core (docs/performance.md, "Ensembles"). Fewer frequencies than
/// threads keep the solver's automatic choice.
pub fn sweep(
    scene: &Scene,
    betas: &[f64],
    opt: &PointOptions,
    show_progress: bool,
) -> Result<Vec<PointResult>, String> {
    let pb = show_progress.then(|| {
        crate::progress::bar(
            opt.duration * betas.len() as f64,
            &format!("sweep {} frequencies", betas.len()),
        )
    });
    let policy = (betas.len() >= rayon::current_num_threads()).then_some(ThreadPolicy::One);
    let res: Result<Vec<_>, String> = betas
        .par_iter()
        .map(|&b| run_point_with(scene, b, opt, pb.as_ref(), policy))
        .collect();
    if let Some(pb) = pb {
        pb.finish_and_clear();
    }
    res
}

/// Mechanical-model wave height at `x` (m from the left wall): `η(x) = −Σ Γ_n X_n cos(k_n x)`
/// over odd modes (docs/model.md; `η(L) = Σ Γ_n X_n`), with mode-1 damping `zeta1` (ζ_w +
/// ζ_eq from the amplitude iteration) and ζ_w on higher modes.
fn mech_eta(tank: &RectTank, a: f64, omega: f64, zeta1: f64, n_modes: usize, x: f64) -> f64 {
    let mut eta = tld_cosim::Complex64::new(0.0, 0.0);
    for i in 0..n_modes.max(1) {
        let n = 2 * i + 1;
        let (w, z) = (tank.omega(n), if n == 1 { zeta1 } else { tank.zeta_w(n) });
        let xn = tld_cosim::Complex64::new(a * omega * omega, 0.0)
            / tld_cosim::Complex64::new(w * w - omega * omega, 2.0 * z * w * omega);
        eta -= xn * tank.participation(n) * (tank.k(n) * x).cos();
    }
    eta.norm()
}

/// The mechanical model's frequency response as a [`CURVE_COLUMNS`] table: base amplitude `x0`,
/// `n_modes` odd modes (1 = the equivalent mechanical model of eq. 6.29), amplitude-dependent screen
/// damping ζ_eq (docs/model.md). Linear, so every max is `+|amplitude|` and min `−|amplitude|`;
/// wave height at [`PROBE_X`].
pub fn mech_table(tank: &RectTank, x0: f64, betas: &[f64], n_modes: usize) -> Table {
    let mut tab = Table::new(&CURVE_COLUMNS);
    for fp in tank.sweep(x0, betas, n_modes, true) {
        let beta = fp.omega / tank.omega(1);
        let e = mech_eta(tank, x0, fp.omega, fp.zeta1, n_modes, PROBE_X * tank.l) / tank.h;
        let (f, s) = (fp.force_norm(), fp.sloshing_norm());
        tab.push(vec![beta, fp.omega, e, -e, f, -f, s, -s]);
    }
    tab
}

/// Dense β grid over the span of `betas` (for smooth model curves).
pub fn dense_betas(betas: &[f64]) -> Vec<f64> {
    let lo = betas.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = betas.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![lo];
    }
    (0..=400)
        .map(|k| lo + (hi - lo) * k as f64 / 400.0)
        .collect()
}

/// Plot a frequency response: wave height at 0.05 L, normalised water force, normalised sloshing
/// force against β; SPH points (max and min) if given, mechanical-model lines.
pub fn plot_curves(
    path: &Path,
    title: &str,
    sph: Option<&Table>,
    mech: &Table,
) -> Result<(), String> {
    let titles = [
        format!("{title}: wave height at 0.05 L"),
        "Normalised water force Fw/(mw w^2 X0), eq. 2.27".to_string(),
        "Normalised sloshing force Fs/(mw w^2 X0), Fs = Fx + mw ax (eq. 2.27)".to_string(),
    ];
    let ylabels = ["eta/h [1]", "Fw/(mw w^2 X0) [1]", "Fs/(mw w^2 X0) [1]"];
    let mut panels = Vec::new();
    for (p, &k) in [2usize, 4, 6].iter().enumerate() {
        // the max column k and the min column k + 1 of a table
        let pair = |t: &Table, labels: [&'static str; 2], markers: bool| {
            [0, 1].map(|i| Series {
                label: labels[i],
                points: t.points(k + i),
                markers,
            })
        };
        let mut series = Vec::new();
        if let Some(s) = sph {
            series.extend(pair(s, ["SPH max", "SPH min"], true));
        }
        series.extend(pair(mech, ["mech. model +", "mech. model -"], false));
        panels.push(Panel {
            title: &titles[p],
            x_label: "beta = w/w1 [1]",
            y_label: ylabels[p],
            log_y: false,
            series,
        });
    }
    plot::write(path, &panels)
}

/// Normalised error eq. 2.28, `E = sqrt(Σ (x_a − x_b)² / Σ x_b²)`, of every [`CURVE_COLUMNS`]
/// response column present in both tables; `b` (the reference) is interpolated linearly to the β of
/// `a` (points of `a` outside `b`'s β range are skipped). Returns (column, E, points used).
pub fn compare(a: &Table, b: &Table) -> Result<Vec<(String, f64, usize)>, String> {
    let find = |t: &Table, name: &str| t.header.iter().position(|h| h == name);
    let (ia, ib) = (
        find(a, CURVE_COLUMNS[0]).ok_or("first table has no 'beta [1]' column")?,
        find(b, CURVE_COLUMNS[0]).ok_or("second table has no 'beta [1]' column")?,
    );
    let mut bb: Vec<&Vec<f64>> = b.rows.iter().collect();
    bb.sort_by(|x, y| x[ib].total_cmp(&y[ib]));
    let bx: Vec<f64> = bb.iter().map(|r| r[ib]).collect();
    if bx.len() < 2 {
        return Err("the reference table needs at least two frequencies".into());
    }
    let mut out = Vec::new();
    for name in &CURVE_COLUMNS[2..] {
        let (Some(ka), Some(kb)) = (find(a, name), find(b, name)) else {
            continue;
        };
        let by: Vec<f64> = bb.iter().map(|r| r[kb]).collect();
        let (mut xm, mut xe) = (Vec::new(), Vec::new());
        for r in &a.rows {
            if r[ia] >= bx[0] - 1e-12 && r[ia] <= bx[bx.len() - 1] + 1e-12 {
                xm.push(r[ka]);
                xe.push(post::interp(&bx, &by, r[ia]));
            }
        }
        out.push((name.to_string(), post::normalised_error(&xm, &xe), xm.len()));
    }
    Ok(out)
}

/// A sweep with its outputs: the frequencies, the per-point settings, where to write.
pub struct SweepOptions {
    /// Frequency ratios.
    pub betas: Vec<f64>,
    /// Per-point settings.
    pub point: PointOptions,
    /// Output directory.
    pub out: PathBuf,
    /// Write one time-history CSV per frequency.
    pub histories: bool,
    /// Modes of the overlaid mechanical model.
    pub modes: usize,
}

/// What a finished sweep reports.
pub struct SweepOutcome {
    /// The resolved scene (dp, dt of a preset applied).
    pub scene: Scene,
    /// The SPH curve: [`CURVE_COLUMNS`] + [`SWEEP_EXTRA`], one row per frequency.
    pub table: Table,
    /// Eq. 2.28 errors of the SPH curve against the mechanical model (column, E, points); empty
    /// for a single frequency.
    pub errors: Vec<(String, f64, usize)>,
    /// Wall time of all frequencies, s.
    pub wall: f64,
}

/// Run a sweep and write `sweep.csv`, `mech.csv`, `sweep.svg`, `sweep.png` (and
/// `histories/beta_*.csv`) into `o.out`.
pub fn run_sweep(scene: &Scene, o: &SweepOptions) -> Result<SweepOutcome, String> {
    let scene = scene.resolved().map_err(|e| e.to_string())?;
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let point = PointOptions {
        keep_history: o.histories,
        ..o.point.clone()
    };
    let t0 = std::time::Instant::now();
    let res = sweep(&scene, &o.betas, &point, true)?;
    let wall = t0.elapsed().as_secs_f64();
    let mut header: Vec<&str> = CURVE_COLUMNS.to_vec();
    header.extend(SWEEP_EXTRA);
    let mut table = Table::new(&header);
    for r in &res {
        table.push(r.row(scene.numerics.dp));
    }
    table.write(&o.out.join("sweep.csv"))?;
    if o.histories {
        let dir = o.out.join("histories");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for r in &res {
            if let Some(h) = &r.history {
                h.write(&dir.join(format!("beta_{:.4}.csv", r.beta)))?;
            }
        }
    }
    let tank = tank_model(&scene);
    let mech_pts = mech_table(&tank, point.x0, &o.betas, o.modes);
    mech_pts.write(&o.out.join("mech.csv"))?;
    let mech_dense = mech_table(&tank, point.x0, &dense_betas(&o.betas), o.modes);
    let title = format!(
        "SPH sweep X0/L = {:.4}, h/L = {:.3}, dp = {} m",
        point.x0 / tank.l,
        tank.h / tank.l,
        scene.numerics.dp
    );
    plot_curves(&o.out.join("sweep.svg"), &title, Some(&table), &mech_dense)?;
    plot_curves(&o.out.join("sweep.png"), &title, Some(&table), &mech_dense)?;
    let errors = if o.betas.len() >= 2 {
        compare(&table, &mech_pts)?
    } else {
        Vec::new()
    };
    Ok(SweepOutcome {
        scene,
        table,
        errors,
        wall,
    })
}

/// The mechanical model's response to `x0 sin(β ω1 t)` (the [`CURVE_COLUMNS`] table and the
/// per-frequency points with their mode-1 damping).
pub struct MechResponse {
    /// The scene's tank model.
    pub tank: RectTank,
    /// [`CURVE_COLUMNS`] at the asked frequencies.
    pub table: Table,
    /// The frequency points behind the rows (ζ1 from the amplitude iteration).
    pub points: Vec<FreqPoint>,
}

/// The mechanical model of `scene` at `betas` with `modes` odd modes; writes `mech.csv`,
/// `mech.svg` and `mech.png` into `out`.
pub fn mech_response(
    scene: &Scene,
    x0: f64,
    betas: &[f64],
    modes: usize,
    out: &Path,
) -> Result<MechResponse, String> {
    let tank = tank_model(scene);
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let table = mech_table(&tank, x0, betas, modes);
    let points = tank.sweep(x0, betas, modes, true);
    table.write(&out.join("mech.csv"))?;
    let title = format!(
        "Mechanical model X0/L = {:.4}, h/L = {:.3}",
        x0 / tank.l,
        tank.h / tank.l
    );
    let dense = mech_table(&tank, x0, &dense_betas(betas), modes);
    plot_curves(&out.join("mech.svg"), &title, None, &dense)?;
    plot_curves(&out.join("mech.png"), &title, None, &dense)?;
    Ok(MechResponse {
        tank,
        table,
        points,
    })
}

#[cfg(test)]
mod tests;
