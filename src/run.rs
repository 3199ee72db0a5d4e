//! Standalone solver run with the scene's `[excitation]` (`tld run`): CSV of t, accelerations,
//! forces, probes and fluid_inside, a time-history plot, optional particle snapshots.
//!
//! The scene describes the excitation ([`tld_solver::scene::Excitation`]); [`scene_signal`] turns
//! each of its signals into a [`tld_cosim::Signal`], the one evaluation of time signals.

use crate::plot::{self, Panel, Series};
use crate::table::Table;
use indicatif::ProgressBar;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use tld_cosim::excitation::{HalfSinePulse, Harmonic, Signal, Tabulated, Zero};
use tld_solver::scene::Signal as SceneSignal;
use tld_solver::{BaseAccel, Scene, Solver};

/// Settings of a standalone run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Simulated duration, s (`None`: the scene's `excitation.duration`).
    pub duration: Option<f64>,
    /// Output directory.
    pub out: PathBuf,
    /// Sample interval of the CSV, s.
    pub output_dt: f64,
    /// Particle snapshots every this many simulated seconds (0 = none).
    pub snapshots: f64,
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Simulated seconds.
    pub duration: f64,
    /// Wall seconds of the run.
    pub wall: f64,
    /// `fluid_inside` at the end.
    pub fluid_inside: f64,
    /// Steps refined at the time-step limit ([`Solver::refinements`]).
    pub refinements: u64,
    /// The written `history.csv`.
    pub history: PathBuf,
}

/// The time signal a scene signal describes (a CSV table is read once, here).
pub fn scene_signal(sig: &SceneSignal) -> Result<Box<dyn Signal>, String> {
    Ok(match sig {
        SceneSignal::Zero => Box::new(Zero),
        SceneSignal::SineAcceleration {
            amplitude,
            frequency,
        } => Box::new(Harmonic {
            amplitude: *amplitude,
            omega: 2.0 * PI * frequency,
            phase: 0.0,
        }),
        SceneSignal::SineDisplacement {
            x0,
            frequency,
            phase_deg,
        } => Box::new(Harmonic::base_displacement_phased(
            *x0,
            2.0 * PI * frequency,
            phase_deg.to_radians(),
        )),
        SceneSignal::Pulse {
            amplitude,
            duration,
        } => Box::new(HalfSinePulse {
            amplitude: *amplitude,
            duration: *duration,
        }),
        SceneSignal::Csv { path } => Box::new(read_signal_table(path)?),
    })
}

/// A two-column `(t, a)` CSV file; non-numeric lines (headers) are skipped.
fn read_signal_table(path: &str) -> Result<Tabulated, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read signal table {path}: {e}"))?;
    let mut rows = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        if cols.len() < 2 {
            continue;
        }
        match (cols[0].parse::<f64>(), cols[1].parse::<f64>()) {
            (Ok(t), Ok(a)) if t.is_finite() && a.is_finite() => rows.push((t, a)),
            (Ok(_), Ok(_)) => return Err(format!("{path}:{}: non-finite value", ln + 1)),
            _ => continue,
        }
    }
    Tabulated::new(rows)
        .ok_or_else(|| format!("{path}: need >= 2 rows (t, a) with strictly increasing t"))
}

/// Run `scene` for its `excitation.duration` (or `o.duration`), writing `history.csv`,
/// `history.svg` and the snapshots into `o.out`; `pb` advances by simulated milliseconds.
/// A failed step keeps the record up to it in `history.csv` and is an `Err` naming the file.
pub fn run(scene: &Scene, o: &RunOptions, pb: &ProgressBar) -> Result<RunSummary, String> {
    let out = &o.out;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    if let Ok((_, Some(note))) = scene.resolved_noting() {
        crate::progress::say(pb, format!("note: {note}"));
    }
    if let Some(w) = scene.added_mass_without_area() {
        crate::progress::say(pb, format!("warning: {w}"));
    }
    let mut solver = crate::start::solver(scene, |l| crate::progress::say(pb, l))?;
    let ax = scene_signal(&scene.excitation.ax)?;
    let az = scene_signal(&scene.excitation.az)?;
    let duration = o.duration.unwrap_or(scene.excitation.duration);
    if duration.is_nan() || duration <= 0.0 {
        return Err(
            "nothing to run: set excitation.duration in the scene or pass --duration".into(),
        );
    }
    let probes = solver.probe_positions().to_vec();
    let mut header = vec![
        "t [s]".to_string(),
        "ax [m/s2]".into(),
        "az [m/s2]".into(),
        "Fx [N]".into(),
        "Fz [N]".into(),
        "Fx_walls [N]".into(),
        "Fz_walls [N]".into(),
    ];
    header.extend(probes.iter().map(|x| format!("eta@{x:.4}m [m]")));
    header.push("fluid_inside [1]".into());
    // raw D14 elevations (surface height minus h, not zeroed at the still level), last
    header.extend(probes.iter().map(|x| format!("eta_raw@{x:.4}m [m]")));
    let mut table = Table {
        header,
        rows: Vec::new(),
    };
    let history = out.join("history.csv");
    let dt = solver.dt();
    let per_out = (o.output_dt / dt).round().max(1.0) as u64;
    let t0 = std::time::Instant::now();
    let mut next_snap = 0.0;
    let nsteps = (duration / dt).round() as u64;
    for k in 0..nsteps {
        let t = solver.time();
        let a = BaseAccel {
            ax: ax.value(t),
            az: az.value(t),
        };
        // as the FMU's doStep: the step is halved (up to MAX_REFINEMENTS times) when a splash
        // breaks the time-step limit; a failure keeps the record up to the failed step
        if let Err(e) = solver.advance(dt, a) {
            table.write(&history)?;
            return Err(format!(
                "{e} (the record up to that step is in {})",
                history.display()
            ));
        }
        if (k + 1) % per_out == 0 {
            let (f, fw) = (solver.force(), solver.force_walls());
            let mut row = vec![solver.time(), a.ax, a.az, f.fx, f.fz, fw.fx, fw.fz];
            row.extend(solver.probe_elevations());
            row.push(solver.fluid_inside());
            row.extend(solver.probe_elevations_raw());
            table.push(row);
            pb.set_position((solver.time() * 1000.0) as u64);
        }
        if o.snapshots > 0.0 && solver.time() + 1e-12 >= next_snap {
            write_snapshot(
                &solver,
                &out.join(format!("particles_{:08.3}.csv", solver.time())),
            )?;
            next_snap += o.snapshots;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    table.write(&history)?;
    plot::write(
        &out.join("history.svg"),
        &history_panels(&table, probes.len()),
    )?;
    Ok(RunSummary {
        duration,
        wall,
        fluid_inside: solver.fluid_inside(),
        refinements: solver.refinements(),
        history,
    })
}

/// The plot of a run record: the force and, with probes, the wave heights.
fn history_panels(table: &Table, n_probes: usize) -> Vec<Panel<'static>> {
    let mut panels = vec![Panel {
        title: "Force of the liquid on the tank",
        x_label: "t [s]",
        y_label: "F [N]",
        log_y: false,
        series: vec![Series {
            label: "Fx",
            points: table.points(3),
            markers: false,
        }],
    }];
    if n_probes > 0 {
        panels.push(Panel {
            title: "Free-surface elevation",
            x_label: "t [s]",
            y_label: "eta [m]",
            log_y: false,
            series: (0..n_probes)
                .map(|k| Series {
                    label: ["probe 1", "probe 2", "probe 3", "probe 4", "probe 5"][k.min(4)],
                    points: table.points(7 + k),
                    markers: false,
                })
                .collect(),
        });
    }
    panels
}

/// Particle snapshot: x, z, u, w, p of every fluid particle.
pub fn write_snapshot(solver: &Solver, path: &Path) -> Result<(), String> {
    let (x, z) = solver.positions();
    let (u, w) = solver.velocities();
    let p = solver.pressures();
    let mut t = Table::new(&["x [m]", "z [m]", "u [m/s]", "w [m/s]", "p [Pa]"]);
    for i in 0..x.len() {
        t.push(vec![x[i], z[i], u[i], w[i], p[i]]);
    }
    t.write(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hard resonant case whose fixed steps trip the time-step limit (the case of
    /// `advance_refines_the_step_at_the_limit`) runs through: its steps are refined, as in the FMU.
    #[test]
    fn run_refines_at_the_time_step_limit_and_writes_the_record() {
        let mut sc = Scene::default();
        sc.numerics.dp = 0.014;
        sc.numerics.dt = 1.2e-3;
        let l = sc.tank.length;
        sc.excitation.ax = SceneSignal::SineDisplacement {
            x0: 4.0 * 0.05 * l,
            frequency: crate::mechanical::omega1(&sc) / (2.0 * PI),
            phase_deg: 0.0,
        };
        sc.excitation.duration = 2.0;
        let dir = tempfile::tempdir().unwrap();
        let o = RunOptions {
            duration: None,
            out: dir.path().to_path_buf(),
            output_dt: 0.05,
            snapshots: 0.0,
        };
        let r = run(&sc, &o, &ProgressBar::hidden()).expect("the run refines instead of failing");
        assert!(
            r.refinements > 0,
            "the case was chosen to trip the limit at the full step"
        );
        let text = std::fs::read_to_string(dir.path().join("history.csv")).unwrap();
        let last: f64 = text
            .lines()
            .last()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(last > 2.0 - 0.05 - 1.2e-3, "the record ends at {last} s");
    }

    /// The scene's signals evaluate as described: a base displacement is −x0 ω² sin(ω t + φ), a pulse
    /// is a half sine then zero, a CSV table interpolates linearly and is zero outside.
    #[test]
    fn scene_signals_evaluate_as_described() {
        let disp = scene_signal(&SceneSignal::SineDisplacement {
            x0: 0.01,
            frequency: 0.5,
            phase_deg: 0.0,
        })
        .unwrap();
        let t = 0.3;
        let w = PI;
        assert!((disp.value(t) + 0.01 * w * w * (w * t).sin()).abs() < 1e-15);
        // phase_deg = 90: X = x0 cos(w t), released from rest, a = -x0 w^2 cos(w t)
        let released = scene_signal(&SceneSignal::SineDisplacement {
            x0: 0.01,
            frequency: 0.5,
            phase_deg: 90.0,
        })
        .unwrap();
        assert!((released.value(0.0) + 0.01 * w * w).abs() < 1e-15);
        assert!((released.value(t) + 0.01 * w * w * (w * t).cos()).abs() < 1e-15);
        let pulse = scene_signal(&SceneSignal::Pulse {
            amplitude: 2.0,
            duration: 0.5,
        })
        .unwrap();
        assert!((pulse.value(0.25) - 2.0).abs() < 1e-15);
        assert_eq!(pulse.value(0.6), 0.0);
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("a.csv");
        std::fs::write(&csv, "t [s],a [m/s2]\n0,0\n1,2\n2,0\n").unwrap();
        let path = csv.display().to_string();
        let table = scene_signal(&SceneSignal::Csv { path: path.clone() }).unwrap();
        assert!((table.value(0.5) - 1.0).abs() < 1e-15);
        assert!((table.value(1.5) - 1.0).abs() < 1e-15);
        assert_eq!(table.value(2.5), 0.0);
        std::fs::write(&csv, "0,0\n0,1\n").unwrap();
        let e = scene_signal(&SceneSignal::Csv { path }).err().unwrap();
        assert!(e.contains("strictly increasing"), "{e}");
    }
}
