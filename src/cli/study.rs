//! `tld study`.

use clap::Args;
use std::path::PathBuf;
use tld::study::StudyEvent;

#[derive(Args)]
pub struct StudyArgs {
    /// Particle spacings (m), comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.014,0.01,0.007,0.005,0.0035"
    )]
    dp: Vec<f64>,
    /// Time steps (s), comma separated.
    #[arg(long, value_delimiter = ',', default_value = "0.001,0.0005,0.00025")]
    dt: Vec<f64>,
    /// Output directory.
    #[arg(long, default_value = "docs/accuracy-cost")]
    out: PathBuf,
    /// Run the grid with this preset's pressure scheme, guard CFL and density option (e.g.
    /// `accurate`) instead of the default numerics; dp and dt stay the grid's.
    #[arg(long)]
    scheme_of: Option<String>,
    /// Only rebuild the table and plot from the existing CSV.
    #[arg(long)]
    report_only: bool,
}

pub fn main(a: StudyArgs) -> Result<(), String> {
    if a.report_only {
        return tld::study::report(&a.out.join("accuracy-cost.csv"), &a.out);
    }
    let scheme = match &a.scheme_of {
        Some(name) => Some(
            tld_solver::scene::preset(name)
                .ok_or_else(|| format!("--scheme-of: unknown preset '{name}'"))?,
        ),
        None => None,
    };
    tld::study::accuracy(&a.dp, &a.dt, scheme, &a.out, &mut |event| {
        match event {
        StudyEvent::Skipped { dp, dt, reason } => {
            println!("dp = {dp} m, dt = {dt} s: skipped ({reason})")
        }
        StudyEvent::Done(p) => println!(
            "dp = {} m, dt = {} s: period error {:+.2} %, eta {:.4} m, Fx {:.2} N, SDOF rms {:.5} m, {:.2} wall-s/sim-s",
            p.dp,
            p.dt,
            100.0 * p.period_err,
            p.eta_amp,
            p.force_amp,
            p.sdof_rms,
            p.cost
        ),
    }
    })
}
