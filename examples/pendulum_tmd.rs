//! Pendulum TMD–TLD in series on a shake table through the FMU (thesis chapter 6, Table 6.1;
//! docs/model.md, docs/validation.md V8): a frequency sweep 0.8–1.2 f_TMD at constant base
//! amplitude X0, with the full pendulum (eq. 6.6: the tank moves on the arc, `az` active) and the
//! small-angle form (eq. 6.33), printing per-cycle steady-state peaks of the TMD displacement and
//! the wave height and the small-angle / full ratio (the thesis found ~25 % lower wave heights with
//! the small-angle form).
//!
//! Table 6.1 configuration (System 2 by default): total TMD mass 1251 kg (the pendulum mass passed
//! to the structure excludes the water, which acts through `Fz`), tank 0.889 m × 0.785 m, depth
//! 113 mm, f_TMD = 0.60 Hz, ζ_TMD = 0.43 %, damping elements at 25/50/75 % of L.
//!
//! **Damping-element loss coefficient.** Love & Haskett's empirical value is not in the thesis, so it
//! is the parameter `CL`. The default Cl = 0.166 is a flat-plate drag coefficient Cd = 2.0 times the
//! blocked fraction of the breadth (65 mm element / 785 mm): the element force ½ ρ Cd w |u| u written
//! per unit breadth as the D12 screen law ½ ρ Cl b |u| u. An assumption, not a measured value.
//!
//! ```text
//! cargo run --release --example pendulum_tmd -- [X0_M=0.005] [SECONDS_PER_POINT=40] [PRESET=draft] [CL=0.166] [N_POINTS=5]
//! ```
//! Writes `out/pendulum_tmd/sweep.csv` and one history per point.

use std::io::Write;
use std::time::Instant;
use tld::fmu_host::{ensure_fmu, FmuTld, Param};
use tld_cosim::{post, CoSimulation, PendulumKind, PendulumTmd, RectTank, SineBase};

fn arg<T: std::str::FromStr>(args: &[String], i: usize, default: T) -> T {
    args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default)
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let x0: f64 = arg(&args, 0, 0.005);
    let per_point: f64 = arg(&args, 1, 40.0);
    let preset: String = arg(&args, 2, "draft".to_string());
    let cl: f64 = arg(&args, 3, 0.166);
    let n_points: usize = arg(&args, 4, 5);
    // Communication step; the FMU splits it into SPH steps <= its dt, so this also bounds the SPH step
    // (1 ms violates 0.1 h / u_max near resonance: splashes reach ~2 m/s at the walls).
    let dt = tld_solver::scene::preset(&preset)
        .ok_or("PRESET: draft, standard, fine or accurate")?
        .dt
        .min(5e-4);
    let (f_tmd, zeta, l, b, h) = (0.60, 0.0043, 0.889, 0.785, 0.113);
    let m_w = RectTank::clean(l, b, h).water_mass();
    let m = 1251.0 - m_w;
    let fmu = ensure_fmu(true)?;
    // the FMU's path as the log shows it: relative to the working directory where it lies below it
    let shown = std::env::current_dir()
        .ok()
        .and_then(|d| fmu.strip_prefix(d).ok().map(|p| p.to_path_buf()))
        .unwrap_or_else(|| fmu.clone());
    let params = vec![
        ("preset", Param::Str(preset.clone())),
        ("L", Param::Real(l)),
        ("b", Param::Real(b)),
        ("h", Param::Real(h)),
        ("screens", Param::Str("0.25,0.5,0.75".into())),
        ("Cl", Param::Real(cl)),
    ];
    let out = std::path::Path::new("out/pendulum_tmd");
    std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
    let mut csv = std::fs::File::create(out.join("sweep.csv")).map_err(|e| e.to_string())?;
    writeln!(
        csv,
        "beta [1],f [Hz],X_full [m],eta_full [m],X_small [m],eta_small [m]"
    )
    .map_err(|e| e.to_string())?;
    println!("Table 6.1 System 2 through {}: m = {m:.1} kg + water {m_w:.1} kg, f_TMD {f_tmd} Hz, X0 = {x0} m, Cl = {cl}, preset {preset}, step {dt} s, {per_point} s per point", shown.display());
    println!(
        "{:>6} {:>12} {:>12} {:>12} {:>12} {:>10} {:>9}",
        "beta", "X full [m]", "eta full [m]", "X small [m]", "eta small", "small/full", "wall [s]"
    );
    let betas: Vec<f64> = (0..n_points)
        .map(|i| {
            if n_points > 1 {
                0.8 + 0.4 * i as f64 / (n_points - 1) as f64
            } else {
                1.0
            }
        })
        .collect();
    for beta in betas {
        let f = beta * f_tmd;
        let mut res = [(0.0, 0.0); 2];
        let t0 = Instant::now();
        for (k, kind) in [PendulumKind::Full, PendulumKind::SmallAngle]
            .into_iter()
            .enumerate()
        {
            let pend =
                PendulumTmd::tuned(m, f_tmd, zeta, kind).with_base(SineBase::new(x0, f, 2.0));
            let tld = FmuTld::load(&fmu, "pendulum_tmd", &params, false)?;
            let mut sim =
                CoSimulation::new(pend, tld, dt).with_record_every((0.01 / dt).round() as usize);
            sim.run_until(per_point, |_| {})?;
            let hist = sim.history();
            let cycles = ((per_point * f) / 3.0).floor().max(1.0) as usize; // last third of the record
            let period = 1.0 / f;
            let (xmax, xmin) = post::cycle_peaks(&hist.t, &hist.x(), period, cycles);
            let (emax, emin) = post::cycle_peaks(&hist.t, &hist.eta(0), period, cycles);
            res[k] = (0.5 * (xmax - xmin), 0.5 * (emax - emin));
            hist.save_csv(out.join(format!(
                "history_beta{beta:.2}_{}.csv",
                if k == 0 { "full" } else { "small" }
            )))
            .map_err(|e| e.to_string())?;
        }
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "{beta:>6.2} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e} {:>10.3} {wall:>9.1}",
            res[0].0,
            res[0].1,
            res[1].0,
            res[1].1,
            res[1].1 / res[0].1
        );
        writeln!(
            csv,
            "{beta},{f},{},{},{},{}",
            res[0].0, res[0].1, res[1].0, res[1].1
        )
        .map_err(|e| e.to_string())?;
    }
    println!("(amplitudes = half the mean per-cycle peak-to-peak over the last third of each record; eta at x = 0.05 L)");
    Ok(())
}
