//! The accuracy–cost study behind `tld study`: what accuracy costs in time (docs/accuracy-cost.md).
//! A grid of particle spacings dp and time steps dt, each run on three cases: (a) free-sloshing
//! period of T3 vs eq. 2.24, (b) a T3 resonant sweep point (wave height and force amplitude vs the
//! finest run), (c) SDOF–TLD RMS displacement under σ_F = 165 N vs the finest run. Rows are
//! appended to a CSV as they finish (the study is long), then a table and a Pareto plot (error vs
//! wall-s per simulated s) are written.

use crate::mechanical::omega1;
use crate::plot::{self, Panel, Series};
use crate::solver_tld::SolverTld;
use std::f64::consts::PI;
use std::io::Write;
use std::path::Path;
use std::time::Instant;
use tld_cosim::excitation::{BandLimitedNoise, Harmonic, Signal};
use tld_cosim::structure::Sdof;
use tld_solver::scene::Preset;
use tld_solver::{BaseAccel, Scene};

/// One grid point's results.
#[derive(Clone, Debug)]
pub struct Point {
    /// Particle spacing (m).
    pub dp: f64,
    /// Time step (s).
    pub dt: f64,
    /// (a) free-sloshing period error vs eq. 2.24 (fraction).
    pub period_err: f64,
    /// (b) steady resonant wave-height amplitude at 0.05 L (m) and force amplitude (N).
    pub eta_amp: f64,
    /// (b) force amplitude (N).
    pub force_amp: f64,
    /// (c) RMS structure displacement (m).
    pub sdof_rms: f64,
    /// Wall seconds per simulated second (mean over the three cases).
    pub cost: f64,
}

/// The T3 scene of a grid point: spacing dp, step dt, and the pressure scheme, guard CFL and
/// density option of `scheme` when given (a preset's numerics at the grid's dp and dt).
fn scene_for(dp: f64, dt: f64, scheme: Option<Preset>) -> Scene {
    let mut s = Scene::t3_with_screens();
    s.numerics.dp = dp;
    s.numerics.dt = dt;
    if let Some(p) = scheme {
        s.numerics.pressure = p.pressure;
        if let Some(cfl) = p.cfl {
            s.numerics.cfl = cfl;
        }
        if let Some(density) = p.density {
            s.numerics.density = density;
        }
    }
    s
}

/// (a) period of mode 1 from the periodogram peak of eta(0.05 L) - eta(0.95 L) after a 2-cycle
/// resonant start, clean tank.
fn case_period(dp: f64, dt: f64, scheme: Option<Preset>) -> Result<(f64, f64, f64), String> {
    let mut sc = scene_for(dp, dt, scheme);
    sc.screens.clear();
    sc.probes.x = vec![0.05, 0.95];
    let w1 = omega1(&sc);
    let t1 = 2.0 * PI / w1;
    let (t0, tp) = (1.0, 2.0 * t1);
    let amp = 0.004 * sc.liquid.g;
    let mut s = crate::start::solver(&sc, |l| eprintln!("{l}"))?;
    let start = t0 + tp + 0.25 * t1;
    let end = start + 6.0 * t1;
    let mut sig = Vec::new();
    let clock = Instant::now();
    while s.time() < end {
        let t = s.time();
        let ax = if t > t0 && t < t0 + tp {
            amp * (w1 * (t - t0)).sin()
        } else {
            0.0
        };
        s.step(dt, BaseAccel { ax, az: 0.0 })
            .map_err(|e| e.to_string())?;
        if s.time() > start && s.steps() % 4 == 0 {
            let e = s.probe_elevations();
            sig.push((s.time(), e[0] - e[1]));
        }
    }
    let wall = clock.elapsed().as_secs_f64();
    let mean = sig.iter().map(|e| e.1).sum::<f64>() / sig.len() as f64;
    let power = |w: f64| {
        let (c, sn) = sig.iter().fold((0.0, 0.0), |(c, sn), e| {
            (
                c + (e.1 - mean) * (w * e.0).cos(),
                sn + (e.1 - mean) * (w * e.0).sin(),
            )
        });
        c * c + sn * sn
    };
    let best = (0..=1200)
        .map(|k| w1 * (0.7 + 0.0005 * k as f64))
        .max_by(|a, b| power(*a).total_cmp(&power(*b)))
        .unwrap_or(w1);
    Ok((w1 / best - 1.0, wall, s.time()))
}

/// (b) resonant sweep point: X0/L = 0.005 at beta = 1, screens; mean per-cycle amplitude of
/// eta(0.05 L) and Fx over the last 5 cycles of 20 s.
fn case_sweep_point(
    dp: f64,
    dt: f64,
    scheme: Option<Preset>,
) -> Result<(f64, f64, f64, f64), String> {
    let sc = scene_for(dp, dt, scheme);
    let w = omega1(&sc);
    let base = Harmonic::base_displacement(0.005 * sc.tank.length, w);
    let mut s = crate::start::solver(&sc, |l| eprintln!("{l}"))?;
    let period = 2.0 * PI / w;
    let end = 20.0;
    let (mut emax, mut fmax) = (0.0f64, 0.0f64);
    let clock = Instant::now();
    while s.time() < end {
        let t = s.time();
        s.step(
            dt,
            BaseAccel {
                ax: base.value(t),
                az: 0.0,
            },
        )
        .map_err(|e| e.to_string())?;
        if s.time() > end - 5.0 * period && s.steps() % 4 == 0 {
            emax = emax.max(s.probe_elevations()[0].abs());
            fmax = fmax.max(s.force().fx.abs());
        }
    }
    Ok((emax, fmax, clock.elapsed().as_secs_f64(), s.time()))
}

/// (c) SDOF–TLD (thesis 'Random' structure) under sigma_F = 165 N, 40 s, RMS displacement after 5 s.
fn case_sdof(dp: f64, dt: f64, scheme: Option<Preset>) -> Result<(f64, f64, f64), String> {
    let sc = scene_for(dp, dt, scheme);
    let tld = SolverTld(crate::start::solver(&sc, |l| eprintln!("{l}"))?);
    let noise = BandLimitedNoise::thesis(165.0, 1);
    let structure = Sdof::thesis_random().with_force(noise);
    let clock = Instant::now();
    let duration = 40.0;
    let h = tld_cosim::master::run(structure, tld, dt, duration, 4).map_err(|e| e.to_string())?;
    let wall = clock.elapsed().as_secs_f64();
    let x = h.x();
    let fs = h.fs();
    Ok((tld_cosim::post::rms(&x, fs, 5.0), wall, duration))
}

/// Run one grid point (with the numerics of preset `scheme` when given, see [`accuracy`]).
pub fn point(dp: f64, dt: f64, scheme: Option<Preset>) -> Result<Point, String> {
    let (period_err, wa, ta) = case_period(dp, dt, scheme)?;
    let (eta_amp, force_amp, wb, tb) = case_sweep_point(dp, dt, scheme)?;
    let (sdof_rms, wc, tc) = case_sdof(dp, dt, scheme)?;
    Ok(Point {
        dp,
        dt,
        period_err,
        eta_amp,
        force_amp,
        sdof_rms,
        cost: (wa + wb + wc) / (ta + tb + tc),
    })
}

/// What [`accuracy`] reports as it goes.
pub enum StudyEvent {
    /// A grid point the scene validation rejects (dt above the stability limit): skipped.
    Skipped {
        /// Particle spacing, m.
        dp: f64,
        /// Time step, s.
        dt: f64,
        /// The validation's reason.
        reason: String,
    },
    /// A finished grid point (already appended to the CSV).
    Done(Point),
}

/// The study over `dps` x `dts`, appending rows to `out/accuracy-cost.csv` as they finish (each
/// reported to `on_event`; invalid combinations are skipped), then the table and the plot
/// ([`report`]). With `scheme`, each point takes that preset's pressure scheme, guard CFL and
/// density option (e.g. `accurate`: the converged pressure) at the grid's dp and dt.
pub fn accuracy(
    dps: &[f64],
    dts: &[f64],
    scheme: Option<Preset>,
    out: &Path,
    on_event: &mut dyn FnMut(StudyEvent),
) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
    let csv = out.join("accuracy-cost.csv");
    let fresh = !csv.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&csv)
        .map_err(|e| e.to_string())?;
    if fresh {
        writeln!(f, "dp [m],dt [s],period error [1],eta amplitude [m],Fx amplitude [N],SDOF rms X [m],wall-s per simulated s").map_err(|e| e.to_string())?;
    }
    for &dp in dps {
        for &dt in dts {
            if let Err(e) = scene_for(dp, dt, scheme).validate() {
                let reason = e.0[0].reason.clone();
                on_event(StudyEvent::Skipped { dp, dt, reason });
                continue;
            }
            let p = point(dp, dt, scheme)?;
            writeln!(
                f,
                "{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.4}",
                p.dp, p.dt, p.period_err, p.eta_amp, p.force_amp, p.sdof_rms, p.cost
            )
            .map_err(|e| e.to_string())?;
            f.flush().map_err(|e| e.to_string())?;
            on_event(StudyEvent::Done(p));
        }
    }
    report(&csv, out)
}

/// Table (markdown) and Pareto plot from the study CSV; errors of (b) and (c) relative to the
/// finest run present (smallest dp, then smallest dt).
pub fn report(csv: &Path, out: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(csv).map_err(|e| e.to_string())?;
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect())
        .filter(|r: &Vec<f64>| r.len() == 7)
        .collect();
    let mut rows = rows;
    // coarse to fine: dp descending, then dt descending
    rows.sort_by(|a, b| b[0].total_cmp(&a[0]).then(b[1].total_cmp(&a[1])));
    let Some(finest) = rows
        .iter()
        .min_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])))
    else {
        return Err("no rows in the study CSV".into());
    };
    let mut md = String::from("| dp [mm] | dt [ms] | (a) period error vs eq. 2.24 | (b) eta amplitude vs finest | (b) Fx amplitude vs finest | (c) SDOF rms X vs finest | wall-s per simulated s |\n|---|---|---|---|---|---|---|\n");
    let mut pts = [Vec::new(), Vec::new(), Vec::new()];
    for r in &rows {
        let eb = r[3] / finest[3] - 1.0;
        let fb = r[4] / finest[4] - 1.0;
        let ec = r[5] / finest[5] - 1.0;
        md += &format!(
            "| {:.1} | {:.2} | {:+.2} % | {:+.1} % | {:+.1} % | {:+.1} % | {:.2} |\n",
            1e3 * r[0],
            1e3 * r[1],
            100.0 * r[2],
            100.0 * eb,
            100.0 * fb,
            100.0 * ec,
            r[6]
        );
        pts[0].push((r[6], 100.0 * r[2].abs()));
        pts[1].push((r[6], 100.0 * eb.abs()));
        pts[2].push((r[6], 100.0 * ec.abs()));
    }
    std::fs::write(out.join("accuracy-cost-table.md"), md).map_err(|e| e.to_string())?;
    plot::write(
        &out.join("accuracy-cost.svg"),
        &[Panel {
            title: "Accuracy vs cost (T3)",
            x_label: "wall-s per simulated s",
            y_label: "|error| [%]",
            log_y: false,
            series: vec![
                Series {
                    label: "(a) period vs eq. 2.24",
                    points: pts[0].clone(),
                    markers: true,
                },
                Series {
                    label: "(b) wave height vs finest",
                    points: pts[1].clone(),
                    markers: true,
                },
                Series {
                    label: "(c) SDOF rms vs finest",
                    points: pts[2].clone(),
                    markers: true,
                },
            ],
        }],
    )
}
