//! `tld run SCENE.toml`: a standalone solver run with the scene's excitation; CSV of t, Fx, Fz,
//! probes and fluid_inside, a time-history plot, optional particle snapshots.

use crate::plot::{self, Panel, Series};
use crate::table::Table;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use tld_solver::signal::SignalFn;
use tld_solver::{BaseAccel, Scene, Solver};

/// Progress bar over simulated seconds.
pub fn progress(total: f64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new((total * 1000.0).round() as u64);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {percent}% (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(what.to_string());
    pb
}

/// Run `scene` for its `excitation.duration` (or `duration` if given), writing into `out`.
/// Returns how many steps were refined at the time-step limit ([`Solver::refinements`]).
pub fn run(
    scene: &Scene,
    duration: Option<f64>,
    out: &Path,
    output_dt: f64,
    snapshots: f64,
) -> Result<u64, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut solver = Solver::new(scene).map_err(|e| e.to_string())?;
    let ax = SignalFn::new(&scene.excitation.ax)?;
    let az = SignalFn::new(&scene.excitation.az)?;
    let duration = duration.unwrap_or(scene.excitation.duration);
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
    let dt = solver.dt();
    let per_out = (output_dt / dt).round().max(1.0) as u64;
    let pb = progress(duration, "run");
    let t0 = std::time::Instant::now();
    let mut next_snap = 0.0;
    let nsteps = (duration / dt).round() as u64;
    for k in 0..nsteps {
        let t = solver.time();
        let a = BaseAccel {
            ax: ax.at(t),
            az: az.at(t),
        };
        // as the FMU's doStep: the step is halved (up to MAX_REFINEMENTS times) when a splash
        // breaks the time-step limit; a failure keeps the record up to the failed step
        if let Err(e) = solver.advance(dt, a) {
            pb.finish_and_clear();
            table.write(&out.join("history.csv"))?;
            return Err(format!(
                "{e} (the record up to that step is in {})",
                out.join("history.csv").display()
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
        if snapshots > 0.0 && solver.time() + 1e-12 >= next_snap {
            write_snapshot(
                &solver,
                &out.join(format!("particles_{:08.3}.csv", solver.time())),
            )?;
            next_snap += snapshots;
        }
    }
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    table.write(&out.join("history.csv"))?;
    let np = probes.len();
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
    if np > 0 {
        panels.push(Panel {
            title: "Free-surface elevation",
            x_label: "t [s]",
            y_label: "eta [m]",
            log_y: false,
            series: (0..np)
                .map(|k| Series {
                    label: ["probe 1", "probe 2", "probe 3", "probe 4", "probe 5"][k.min(4)],
                    points: table.points(7 + k),
                    markers: false,
                })
                .collect(),
        });
    }
    plot::write(&out.join("history.svg"), &panels)?;
    println!(
        "ran {duration} s simulated in {wall:.1} s wall ({:.3} wall-s per simulated s); fluid_inside = {:.4}; {} steps refined at the time-step limit; wrote {}/history.csv and history.svg",
        wall / duration,
        solver.fluid_inside(),
        solver.refinements(),
        out.display()
    );
    Ok(solver.refinements())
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
    use tld_solver::scene::Signal;

    /// A hard resonant case whose fixed steps trip the time-step limit (the case of
    /// `advance_refines_the_step_at_the_limit`) runs through: its steps are refined, as in the FMU.
    #[test]
    fn run_refines_at_the_time_step_limit_and_writes_the_record() {
        let mut sc = Scene::default();
        sc.numerics.dp = 0.014;
        sc.numerics.dt = 1.2e-3;
        let (l, h, g) = (sc.tank.length, sc.tank.depth, sc.liquid.g);
        let k = std::f64::consts::PI / l;
        let f1 = (g * k * (k * h).tanh()).sqrt() / (2.0 * std::f64::consts::PI);
        sc.excitation.ax = Signal::SineDisplacement {
            x0: 4.0 * 0.05 * l,
            frequency: f1,
        };
        sc.excitation.duration = 2.0;
        let dir = tempfile::tempdir().unwrap();
        let refined =
            run(&sc, None, dir.path(), 0.05, 0.0).expect("the run refines instead of failing");
        assert!(
            refined > 0,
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
}
