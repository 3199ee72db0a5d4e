//! `tld sweep`, `tld mech`, `tld compare`.

use clap::Args;
use std::f64::consts::PI;
use std::path::PathBuf;
use tld::sweep::{self, PointOptions, SweepOptions};
use tld::table::Table;
use tld_cosim::excitation::frequency_grid;
use tld_solver::Scene;

#[derive(Args)]
pub struct SweepArgs {
    /// Scene file (TOML). Omit for T3 with screens at 0.4 L and 0.6 L.
    scene: Option<PathBuf>,
    /// Base displacement amplitude X0 in m.
    #[arg(long)]
    x0: f64,
    /// Frequency ratios beta = w/w1: LO:HI:N, a comma list or one value.
    #[arg(long, default_value = "0.8:1.2:41")]
    beta: String,
    /// Simulated seconds per frequency.
    #[arg(long, default_value_t = 120.0)]
    duration: f64,
    /// Low-pass cut-off in Hz before peak picking (0 = none).
    #[arg(long, default_value_t = 5.0)]
    lowpass: f64,
    /// Fraction of each run (at its end) averaged as steady state.
    #[arg(long, default_value_t = 0.5)]
    steady: f64,
    /// Write histories/beta_*.csv (t, ax, Fx, Fs, eta, per-screen forces) per frequency.
    #[arg(long)]
    histories: bool,
    /// Odd modes of the overlaid mechanical model (1 = equivalent mechanical model).
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// Output directory.
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
}

#[derive(Args)]
pub struct MechArgs {
    /// Scene file (TOML). Omit for T3 with screens.
    scene: Option<PathBuf>,
    /// Base displacement amplitude X0 in m.
    #[arg(long)]
    x0: f64,
    /// Frequency ratios: LO:HI:N, a comma list or one value.
    #[arg(long, default_value = "0.8:1.2:41")]
    beta: String,
    /// Odd modes (1 = equivalent mechanical model).
    #[arg(long, default_value_t = 1)]
    modes: usize,
    /// Output directory.
    #[arg(long, default_value = "out/mech")]
    out: PathBuf,
}

#[derive(Args)]
pub struct CompareArgs {
    /// Model curve (CSV).
    a: PathBuf,
    /// Reference curve (CSV).
    b: PathBuf,
}

/// Parse `--beta`: `LO:HI:N` (N points inclusive, as `numpy.linspace`), a comma list, or one value.
fn parse_betas(s: &str) -> Result<Vec<f64>, String> {
    let bad = || format!("--beta '{s}': expected LO:HI:N, a comma list or a number");
    let p: Vec<&str> = s.split(':').collect();
    let v = match p.as_slice() {
        [lo, hi, n] => {
            let (lo, hi): (f64, f64) = (
                lo.trim().parse().map_err(|_| bad())?,
                hi.trim().parse().map_err(|_| bad())?,
            );
            match n.trim().parse::<usize>().map_err(|_| bad())? {
                0 => return Err(bad()),
                n => frequency_grid(lo, hi, n),
            }
        }
        [list] => list
            .split(',')
            .map(|x| x.trim().parse::<f64>().map_err(|_| bad()))
            .collect::<Result<_, _>>()?,
        _ => return Err(bad()),
    };
    if v.iter().any(|b| !(b.is_finite() && *b > 0.0)) {
        return Err(format!("--beta '{s}': frequency ratios must be > 0"));
    }
    Ok(v)
}

pub fn sweep(a: SweepArgs) -> Result<(), String> {
    let scene = super::load_scene(&a.scene, Scene::t3_with_screens())?;
    let o = SweepOptions {
        betas: parse_betas(&a.beta)?,
        point: PointOptions {
            x0: a.x0,
            duration: a.duration,
            lowpass: (a.lowpass > 0.0).then_some(a.lowpass),
            steady: a.steady,
            ..Default::default()
        },
        out: a.out,
        histories: a.histories,
        modes: a.modes,
    };
    let r = sweep::run_sweep(&scene, &o)?;
    println!(
        "{:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>8}",
        "beta",
        "eta_max/h",
        "eta_min/h",
        "Fw_max",
        "Fw_min",
        "Fs_max",
        "Fs_min",
        "inside",
        "wall [s]"
    );
    for r in &r.table.rows {
        println!(
            "{:>7.4} {:>9.4} {:>9.4} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>7.4} {:>8.1}",
            r[0], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[11]
        );
    }
    let n = r.table.rows.len();
    let num = &r.scene.numerics;
    println!(
        "{n} frequencies x {} s, dp = {} m, dt = {} s: wall {:.1} s ({:.2} wall-s per simulated s overall)",
        o.point.duration,
        num.dp,
        num.dt,
        r.wall,
        r.wall / (o.point.duration * n as f64)
    );
    for (name, e, n) in &r.errors {
        println!("E (eq. 2.28) SPH vs mechanical model, {name}: {e:.4} ({n} points)");
    }
    println!(
        "wrote {}/sweep.csv, mech.csv, sweep.svg, sweep.png",
        o.out.display()
    );
    Ok(())
}

pub fn mech(a: MechArgs) -> Result<(), String> {
    let scene = super::load_scene(&a.scene, Scene::t3_with_screens())?;
    let betas = parse_betas(&a.beta)?;
    let m = sweep::mech_response(&scene, a.x0, &betas, a.modes, &a.out)?;
    let tank = &m.tank;
    println!(
        "mechanical model: L = {} m, h = {} m, b = {} m, m_w = {:.2} kg, m_eq = {:.2} kg, f1 = {:.4} Hz, zeta_w = {:.5}, screens {:?} Cl = {}, zeta_eq = {:.4} X [1/m]",
        tank.l,
        tank.h,
        tank.b,
        tank.water_mass(),
        tank.m_eq(),
        tank.omega(1) / (2.0 * PI),
        tank.zeta_w(1),
        tank.screens,
        tank.cl,
        tank.screen_coefficient()
    );
    println!(
        "{:>7} {:>10} {:>10} {:>10} {:>8}",
        "beta", "eta/h", "Fw_norm", "Fs_norm", "zeta1"
    );
    for (r, fp) in m.table.rows.iter().zip(&m.points) {
        println!(
            "{:>7.4} {:>10.4} {:>10.4} {:>10.4} {:>8.4}",
            r[0], r[2], r[4], r[6], fp.zeta1
        );
    }
    println!("wrote {}/mech.csv, mech.svg, mech.png", a.out.display());
    Ok(())
}

pub fn compare(a: CompareArgs) -> Result<(), String> {
    let (ta, tb) = (Table::read(&a.a)?, Table::read(&a.b)?);
    let res = sweep::compare(&ta, &tb)?;
    if res.is_empty() {
        return Err("no common response columns".into());
    }
    println!(
        "normalised error E = sqrt(sum (a - b)^2 / sum b^2) (eq. 2.28), {} vs reference {}:",
        a.a.display(),
        a.b.display()
    );
    for (name, e, n) in res {
        println!("{name:>26}: E = {e:.4} ({n} points)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_betas;

    #[test]
    fn parse_betas_forms() {
        assert_eq!(
            parse_betas("0.8:1.2:5").unwrap(),
            vec![0.8, 0.9, 1.0, 1.1, 1.2]
        );
        assert_eq!(parse_betas("1.01").unwrap(), vec![1.01]);
        assert_eq!(parse_betas("0.9, 1.1").unwrap(), vec![0.9, 1.1]);
        assert!(parse_betas("0.8:1.2").is_err());
        assert!(parse_betas("0.8:1.2:0").is_err());
        assert!(parse_betas("a:b:3").is_err());
        assert!(parse_betas("-1").is_err());
    }
}
