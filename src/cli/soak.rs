//! `tld soak`.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;
use std::path::PathBuf;
use tld::soak::{self, Method, SoakOptions, CHECKPOINT_WALL};

#[derive(Args)]
pub struct SoakArgs {
    /// Simulated seconds per method (the thesis: 3.75 h = 13 500 s).
    #[arg(long, default_value_t = 1800.0)]
    duration: f64,
    /// Containment methods, comma separated: bare (q_b = 2.0, Adami walls alone), muta (q_b = 1.0), reflection (q_b = 2.0 + reflection), muta+reflection (q_b = 1.0 + reflection: the product default), buffer (q_b = 2.0 + buffer zone), layers4 (q_b = 2.0, four wall layers).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "bare,muta,reflection,muta+reflection,buffer",
        value_parser = PossibleValuesParser::new(
            Method::ALL.map(|m| PossibleValue::new(m.name()).help(m.describe()))
        )
        .map(|s| Method::from_name(&s).expect("a listed method"))
    )]
    methods: Vec<Method>,
    /// Force RMS sigma_F in N (band 0.2-1.2 Hz).
    #[arg(long, default_value_t = 300.0)]
    sigma: f64,
    /// Seed of the noise phases.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Accuracy preset: draft (dp 10 mm, dt 1 ms), standard (7 mm, 0.5 ms), fine (5 mm, 0.5 ms) or accurate (converged pressure, 7 mm, 2 ms); the communication step is its dt.
    #[arg(long, default_value = "draft")]
    preset: String,
    /// Sampling interval of fluid_inside in simulated s.
    #[arg(long, default_value_t = 1.0)]
    sample: f64,
    /// Simulated seconds skipped by the RMS values (default 15 % of the record).
    #[arg(long)]
    skip: Option<f64>,
    /// Methods run at once, each on its own thread of a pool of this size (1 = one after another; the machine has 2 cores).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Output directory.
    #[arg(long, default_value = "docs/containment-soak")]
    out: PathBuf,
}

/// This process's command line as `tld ARGS…` (shell-quoted where needed), prefixed with
/// `RAYON_NUM_THREADS=n` when that is set: what the summary records as "the command".
fn command_line() -> String {
    let quote = |a: String| {
        let safe = !a.is_empty()
            && a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-./,+:=@".contains(c));
        if safe {
            a
        } else {
            format!("'{}'", a.replace('\'', "'\\''"))
        }
    };
    let mut parts = Vec::new();
    if let Ok(n) = std::env::var("RAYON_NUM_THREADS") {
        parts.push(format!("RAYON_NUM_THREADS={}", quote(n)));
    }
    parts.push("tld".to_string());
    parts.extend(std::env::args().skip(1).map(quote));
    parts.join(" ")
}

pub fn main(a: SoakArgs) -> Result<(), String> {
    let o = SoakOptions {
        duration: a.duration,
        methods: a.methods,
        sigma: a.sigma,
        seed: a.seed,
        preset: a.preset,
        sample: a.sample,
        skip: a.skip,
        jobs: a.jobs,
        out: a.out,
        progress: true,
        command: command_line(),
        checkpoint: CHECKPOINT_WALL,
    };
    soak::validate(&o)?;
    let (lo, hi) = soak::wall_per_simulated_s(&o.preset);
    let runs_at_once = o.jobs.clamp(1, o.methods.len().max(1)) as f64;
    let total = o.duration * (o.methods.len() as f64 / runs_at_once).ceil();
    println!(
        "containment soak: {} method(s), {} s each, σ_F = {} N (seed {}), preset {}; expected wall time ≈ {:.0}–{:.0} min",
        o.methods.len(),
        o.duration,
        o.sigma,
        o.seed,
        o.preset,
        lo * total / 60.0,
        hi * total / 60.0
    );
    let done = soak::soak(&o)?;
    print!("{}", soak::table_md(&done));
    super::print_written(&[
        o.out.join("soak.csv"),
        o.out.join("soak.svg"),
        o.out.join("summary.md"),
    ]);
    Ok(())
}
