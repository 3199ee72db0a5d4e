//! SDOF–TLD under band-limited white noise through the FMU (thesis chapter 3; docs/validation.md
//! V7).
//!
//! The 'Random' structure of Table 3.1 (Ms = 4480 kg, Cs = 31 N s/m, Ks = 55 100 N/m, f_s = 0.558 Hz,
//! ζ_s = 0.099 %) carries the T3 TLD (the FMU defaults: 0.966 m × 0.966 m, h = 0.119 m, screens at
//! 0.4 L and 0.6 L, Cl = 2.16) and is driven by σ_F = 165 N white noise on 0.2–1.2 Hz. The example
//! sweeps σ_F (like thesis Table 3.3's amplitude dependence) and prints, per level, RMS X with and
//! without the TLD (bare: analytic, eq. 5.11's σ_x) and ζ_eff (eq. 5.11); it writes
//! `out/sdof_random/history_<sigma>.csv`.
//!
//! ```text
//! cargo run --release --example sdof_random -- [DURATION_S=60] [PRESET=draft] [SIGMA_N=165 ...]
//! ```
//! Cost: ≈ 1–2 wall-s per simulated s at `standard`, a fraction of that at `draft`.

use std::time::Instant;
use tld::fmu_host::{ensure_fmu, FmuTld, Param};
use tld_cosim::{post, BandLimitedNoise, CoSimulation, Sdof};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let duration: f64 = args
        .first()
        .map_or(Ok(60.0), |s| s.parse())
        .map_err(|e| format!("DURATION: {e}"))?;
    let preset = args.get(1).cloned().unwrap_or_else(|| "draft".into());
    let sigmas: Vec<f64> = if args.len() > 2 {
        args[2..]
            .iter()
            .map(|s| s.parse().map_err(|e| format!("SIGMA: {e}")))
            .collect::<Result<_, _>>()?
    } else {
        vec![165.0]
    };
    let dt = tld_solver::scene::preset(&preset)
        .ok_or("PRESET: draft, standard, fine or accurate")?
        .dt;
    let fmu = ensure_fmu(true)?;
    let Sdof { ms, cs, ks, .. } = Sdof::thesis_random();
    let zeta_s = cs / (2.0 * (ks * ms).sqrt());
    let skip = 0.2 * duration;
    std::fs::create_dir_all("out/sdof_random").map_err(|e| e.to_string())?;
    println!("'Random' structure + T3 TLD through {} (preset {preset}, step {dt} s), {duration} s per level, stats after {skip} s", fmu.display());
    println!(
        "{:>8} {:>12} {:>12} {:>10} {:>12} {:>10}",
        "sigma_F", "RMS X [m]", "bare [m]", "zeta_eff", "max eta [m]", "wall-s/s"
    );
    for sigma in sigmas {
        let noise = BandLimitedNoise::thesis(sigma, 1);
        let tld = FmuTld::load(
            &fmu,
            "sdof_random",
            &[("preset", Param::Str(preset.clone()))],
            false,
        )?;
        let mut sim = CoSimulation::new(Sdof::new(ms, cs, ks).with_force(noise.clone()), tld, dt)
            .with_record_every((0.01 / dt).round() as usize);
        let t0 = Instant::now();
        sim.run_until(duration, |_| {})?;
        let wall = t0.elapsed().as_secs_f64();
        let h = sim.history();
        let fs = h.fs();
        let sx = post::rms(&h.x(), fs, skip);
        let (bx, _) = post::sdof_rms_flat(ms, cs, ks, noise.psd_level(), 0.2, 1.2);
        let eta = (0..3)
            .map(|i| post::peak(&h.eta(i), fs, skip))
            .fold(0.0, f64::max);
        println!(
            "{sigma:>8.1} {sx:>12.4e} {bx:>12.4e} {:>9.2}% {eta:>12.4e} {:>10.2}",
            100.0 * post::effective_damping(zeta_s, bx, sx),
            wall / duration
        );
        h.save_csv(format!("out/sdof_random/history_{sigma}.csv"))
            .map_err(|e| e.to_string())?;
    }
    println!(
        "(zeta_s = {:.3} %; CSVs in out/sdof_random/)",
        100.0 * zeta_s
    );
    Ok(())
}
