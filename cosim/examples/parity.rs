//! Writes a co-simulation history as CSV to stdout for the Rust/Python master parity check
//! (`tests/python/test_master_parity.py`). Usage: `cargo run --release -p tld-cosim --example parity -- CASE`
//! with CASE = `sdof` (Table 3.1 structure, σ_F = 165 N noise, rigid 111 kg liquid) or `pendulum`
//! (full pendulum, 5 mm sine base with a 2-cycle ramp, rigid 111 kg liquid).

use tld_cosim::excitation::BandLimitedNoise;
use tld_cosim::master::run;
use tld_cosim::{PendulumKind, PendulumTmd, RigidMassTld, Sdof, SineBase};

fn main() {
    let case = std::env::args().nth(1).unwrap_or_else(|| "sdof".into());
    let h = match case.as_str() {
        "sdof" => {
            let noise = BandLimitedNoise::new(0.2, 1.2, 165.0, 512.0, 50.0, 11);
            run(
                Sdof::thesis_random().with_force(noise),
                RigidMassTld::new(111.0),
                0.005,
                60.0,
                10,
            )
        }
        "pendulum" => {
            let p = PendulumTmd::tuned(1140.0, 0.55, 0.003, PendulumKind::Full)
                .with_base(SineBase::new(0.005, 0.56, 2.0));
            run(p, RigidMassTld::new(111.0), 0.002, 60.0, 10)
        }
        other => panic!("unknown case {other}"),
    }
    .expect("run");
    h.write_csv(std::io::stdout().lock()).expect("write");
}
