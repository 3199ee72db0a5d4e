//! `tld demo`.

use clap::Args;
use std::path::PathBuf;
use tld::cosim::{cost_estimate, report_text, run_case, write_outputs};
use tld::demo::DemoOptions;

#[derive(Args)]
pub struct DemoArgs {
    /// Simulated duration in s (the solver costs ~1-2 wall-s per simulated s at T3 defaults).
    #[arg(long, default_value_t = 120.0)]
    duration: f64,
    /// Communication step in s (default = SPH dt: the preset's dt, else 5e-4 s).
    #[arg(long)]
    step: Option<f64>,
    /// Force RMS sigma_F in N.
    #[arg(long, default_value_t = 165.0)]
    sigma: f64,
    /// Seed of the noise phases.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// FMU accuracy preset: draft, standard, fine or accurate (default: FMU defaults dp = 7 mm, dt = 5e-4 s).
    #[arg(long)]
    preset: Option<String>,
    /// Seconds skipped by the statistics (default 15 % of the record).
    #[arg(long)]
    skip: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
}

pub fn main(a: DemoArgs) -> Result<(), String> {
    let o = DemoOptions {
        duration: a.duration,
        comm_step: a.step,
        sigma: a.sigma,
        seed: a.seed,
        preset: a.preset,
        skip: a.skip,
        out: a.out,
    };
    let mut case = tld::demo::case(&o)?;
    println!("packaging the FMU (its library is built in target/fmu-build) …");
    let fmu = tld::fmu_host::ensure_fmu(true)?;
    println!("FMU: {}", fmu.display());
    let (lo, hi) = cost_estimate(o.preset.as_deref());
    println!(
        "'Random' structure (Table 3.1) + T3 TLD (screens 0.4, 0.6; preset {}), σ_F = {} N white noise 0.2–1.2 Hz (seed {}), {} s simulated at step {:.1e} s",
        o.preset.as_deref().unwrap_or("none: dp 7 mm, dt 5e-4 s"),
        o.sigma,
        o.seed,
        o.duration,
        case.comm_step
    );
    println!(
        "expected wall time ≈ {:.0}–{:.0} s ({lo}–{hi} wall-s per simulated s)",
        lo * o.duration,
        hi * o.duration
    );
    let r = run_case(&mut case, &fmu)?;
    print!("{}", report_text(&case, &r));
    super::print_written(&write_outputs(&case, &r)?);
    Ok(())
}
