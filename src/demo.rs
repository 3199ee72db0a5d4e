//! The main job end to end (`tld demo`; docs/validation.md V7; thesis chapter 3): the thesis's
//! 'Random' structure (Table 3.1: Ms = 4480 kg, Cs = 31 N s/m, Ks = 55 100 N/m, f_s = 0.558 Hz,
//! ζ_s = 0.099 %) carrying the T3 TLD (the FMU defaults: L = b = 0.966 m, h = 0.119 m, screens at 0.4 L
//! and 0.6 L, Cl = 2.16) under a band-limited white-noise force (0.2–1.2 Hz, σ_F = 165 N, fixed
//! seed) through the FMU, with the staggered master of `tld_cosim::master` (communication step =
//! SPH dt = 5e-4 s). The report ([`crate::cosim::report_text`]) gives RMS/peak displacement and
//! acceleration with the TLD and of the bare structure (analytic, `post::sdof_rms_flat`), ζ_eff
//! (eq. 5.11) and the wall time; the outputs ([`crate::cosim::write_outputs`]) are
//! `history.csv`, `maf.csv`, `maf.svg` (squared MAF: eq. 3.17 and its H1 estimate with the TLD,
//! the bare structure, the TLD's linear mechanical model) and `history.svg`.

use crate::cosim::{Case, Kind};
use crate::fmu_host::Param;
use std::path::PathBuf;
use tld_cosim::mech::RectTank;
use tld_cosim::{BandLimitedNoise, Sdof};

/// Options of the demo.
pub struct DemoOptions {
    /// Simulated seconds.
    pub duration: f64,
    /// Communication step, s (`None`: the SPH dt — the preset's, else 5e-4 s).
    pub comm_step: Option<f64>,
    /// Force RMS σ_F, N.
    pub sigma: f64,
    /// Noise seed.
    pub seed: u64,
    /// FMU accuracy preset (`draft`, `standard`, `fine`), if any.
    pub preset: Option<String>,
    /// Seconds skipped by the statistics (default 15 % of the record).
    pub skip: Option<f64>,
    /// Output directory.
    pub out: PathBuf,
}

/// The demo as a co-simulation case (run it with [`crate::cosim::run_case`]).
pub fn case(o: &DemoOptions) -> Result<Case, String> {
    let mut comm_step = 5e-4;
    if let Some(p) = &o.preset {
        comm_step = tld_solver::scene::preset(p)
            .ok_or_else(|| format!("--preset {p}: expected draft, standard, fine or accurate"))?
            .dt;
    }
    let noise = BandLimitedNoise::thesis(o.sigma, o.seed);
    let structure = Sdof::thesis_random().with_force(noise.clone());
    let (ms, cs, ks) = (structure.ms, structure.cs, structure.ks);
    let params = o
        .preset
        .iter()
        .map(|p| ("preset".to_string(), Param::Str(p.clone())))
        .collect();
    Ok(Case {
        title: "tld demo: SDOF 'Random' + T3 TLD through the FMU".into(),
        structure: Box::new(structure),
        kind: Kind::Sdof {
            ms,
            cs,
            ks,
            noise: Some(noise),
            mech: Some(Box::new(RectTank::tait_t3())),
        },
        params,
        with_tld: true,
        duration: o.duration,
        comm_step: o.comm_step.unwrap_or(comm_step),
        record_dt: 0.01,
        skip: o.skip.unwrap_or(0.15 * o.duration).min(0.9 * o.duration),
        out: o.out.clone(),
        progress: true,
    })
}
