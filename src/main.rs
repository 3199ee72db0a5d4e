//! `tld` — command-line front end of the TunedLiquidDamper project: standalone SPH runs,
//! benchmarks, the FMU packager and the structure–TLD co-simulation demo. It parses the
//! arguments and calls the `tld` library.

mod cli;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "tld", version, about = "Tuned liquid damper: explicit ISPH sloshing tank, FMI 2.0 co-simulation FMU, studies", long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scene standalone with its [excitation]: writes history.csv (t [s], ax, az [m/s2], Fx, Fz [N], eta [m], fluid_inside) and history.svg.
    Run(cli::run::RunArgs),
    /// Build the FMI 2.0 Co-Simulation FMU: writes target/fmu/TunedLiquidDamper.fmu (modelDescription.xml, binaries/linux64/TunedLiquidDamper.so, resources/, documentation/). The library is built without debug info in target/fmu-build, for glibc 2.17 when cargo-zigbuild is on PATH or in .venv/bin (./test.sh installs it), else natively; TLD_FMU_BUILD=auto|portable|native.
    Fmu(cli::fmu::FmuArgs),
    /// Accuracy–cost study (docs/accuracy-cost.md): dp x dt grid on T3 — (a) free-sloshing period vs eq. 2.24, (b) a resonant sweep point vs the finest run, (c) SDOF–TLD RMS displacement vs the finest run; appends to OUT/accuracy-cost.csv, writes a markdown table and a Pareto plot (error vs wall-s per simulated s).
    Study(cli::study::StudyArgs),
    /// Benchmark T3 at defaults under resonant sine base motion X0/L = 0.005: prints wall-s per simulated s and particle-steps/s for 1 and 2 threads (--threads); --fmu through the FMU; --peer splishsplash beside SPlisHSPlasH 2.19 DFSPH (PyPI, installed into target/bench-venv), alternating, with the ratio of every pair.
    Bench(cli::bench::BenchArgs),
    /// Main job: package the FMU, couple the thesis's 'Random' SDOF structure (Table 3.1) to the T3 TLD through it under sigma_F = 165 N band-limited white noise; prints RMS/peak, zeta_eff (eq. 5.11), wall time; writes out/demo/history.csv, maf.csv (squared MAF: eq. 3.17, H1, bare, linear mechanical model), maf.svg, history.svg.
    Demo(cli::demo::DemoArgs),
    /// Co-simulate any structure/excitation/TLD combination through the FMU from a TOML file ([structure], [excitation], [tld], duration, comm_step, out); see examples/cosim_*.toml.
    Cosim(cli::cosim::CosimArgs),
    /// Frequency sweep under sinusoidal base displacement X0 sin(beta w1 t) (thesis §2.4, eq. 2.24-2.27): writes sweep.csv, mech.csv and sweep.svg (SPH beside the mechanical model).
    Sweep(cli::sweep::SweepArgs),
    /// Linear equivalent mechanical model (Tait 2008) response to X0 sin(beta w1 t): prints and writes mech.csv, mech.svg.
    Mech(cli::sweep::MechArgs),
    /// Containment soak (D15, docs/validation.md V10, thesis §4.4): the 'Random' SDOF structure + T3 TLD (screens 0.4 L, 0.6 L) under band-limited white noise for a long record, once per containment method, driving the solver directly (no FMU); writes OUT/soak.csv (t [s], fluid_inside per method), OUT/soak.svg and OUT/summary.md (particles lost, reflections, RMS X, wall time, the command line). A method that fails (StepError) is recorded with its time and message; the others still run.
    Soak(cli::soak::SoakArgs),
    /// Normalised error (eq. 2.28) of sweep curve A against reference curve B (CSV from sweep or mech).
    Compare(cli::sweep::CompareArgs),
}

fn main() {
    let result = match Cli::parse().cmd {
        Cmd::Run(a) => cli::run::main(a),
        Cmd::Fmu(a) => cli::fmu::main(a),
        Cmd::Study(a) => cli::study::main(a),
        Cmd::Bench(a) => cli::bench::main(a),
        Cmd::Demo(a) => cli::demo::main(a),
        Cmd::Cosim(a) => cli::cosim::main(a),
        Cmd::Sweep(a) => cli::sweep::sweep(a),
        Cmd::Mech(a) => cli::sweep::mech(a),
        Cmd::Soak(a) => cli::soak::main(a),
        Cmd::Compare(a) => cli::sweep::compare(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
