//! `tld cosim`.

use clap::Args;
use std::path::PathBuf;
use tld::cosim::{cost_estimate, load_scene, report_text, run_case, write_outputs};

#[derive(Args)]
pub struct CosimArgs {
    /// Co-simulation scene (TOML).
    scene: PathBuf,
    /// Re-package the FMU even if target/fmu/TunedLiquidDamper.fmu exists.
    #[arg(long)]
    rebuild: bool,
}

pub fn main(a: CosimArgs) -> Result<(), String> {
    let mut setup = load_scene(&a.scene, a.rebuild)?;
    let case = &mut setup.case;
    if case.with_tld {
        let (lo, hi) = cost_estimate(setup.preset.as_deref());
        println!(
            "FMU {}; expected {:.0}–{:.0} s wall for {} simulated s",
            setup.fmu.display(),
            lo * case.duration,
            hi * case.duration,
            case.duration
        );
    }
    let r = run_case(case, &setup.fmu)?;
    print!("{}", report_text(case, &r));
    super::print_written(&write_outputs(case, &r)?);
    Ok(())
}
