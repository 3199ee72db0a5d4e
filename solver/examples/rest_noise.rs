//! The liquid at rest as the rest tests see it, for several roundings of the same scene: gravity
//! moved by a few units in the last place (ulps) changes nothing physical but every rounding, so
//! the spread of a figure over such draws is the spread a reordering of sums would give it.
//!
//! ```text
//! cargo run --release -p tld-solver --example rest_noise -- t3 [PRESET] [ULPS] [dt=S] [nu=M2/S] [free_surface=F] [settle=S]
//! cargo run --release -p tld-solver --example rest_noise -- v1 [H/DP] [ULPS] [settle=S]
//! ```
//!
//! `t3`: T3 with screens and 11 probes from 0.02 L to 0.98 L at PRESET (`standard` by default,
//! or `accurate`), 10 s at rest from the default start, as the `probes_*_at_rest_*` tests: per draw
//! the largest |eta| sampled every 0.05 s (dp), the largest time-mean |eta| over the probes
//! (the gauges' zero, dp), the RMS particle speed (mean over the samples
//! after 1 s) and the fastest particle (mm/s), and at 10 s the RMS speed by depth row (mm/s,
//! row k = k..k+1 dp below the still depth). `dt`, `nu`, `free_surface` and `settle` replace the
//! scene's step (the preset's dp kept), viscosity, free-surface threshold and settling time.
//!
//! `v1`: the hydrostatic tank of V1 at H/DP (1.2 by default) from the default start, 10 s at rest,
//! as the `v1_hydrostatic_tank_default_start_*` tests: per draw the largest particle displacement over
//! the run (dp).
//!
//! ULPS is a comma-separated list of offsets of g in ulps (default `0,1,-1,2,-2,3,-3`).

use tld_solver::{BaseAccel, Scene, Solver};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (options, plain): (Vec<&String>, Vec<&String>) = args.iter().partition(|a| a.contains('='));
    let plain: Vec<&str> = plain.iter().map(|s| s.as_str()).collect();
    let ulps: Vec<i64> = plain
        .get(2)
        .unwrap_or(&"0,1,-1,2,-2,3,-3")
        .split(',')
        .map(|k| k.parse().expect("ULPS: integers"))
        .collect();
    match plain.first().copied().unwrap_or("t3") {
        "t3" => {
            let preset = plain.get(1).copied().unwrap_or("standard");
            println!("T3 with screens at rest, preset {preset} {options:?}");
            println!("ulps  largest |eta| (dp)  largest mean eta (dp)  RMS speed (mm/s)  fastest (mm/s)  RMS speed by depth row at 10 s (mm/s)");
            for k in ulps {
                let sc = t3(preset, &options, k);
                t3_draw(&sc, k);
            }
        }
        "v1" => {
            let h_dp: f64 = plain.get(1).map_or(1.2, |v| v.parse().expect("H/DP"));
            let mut settle = options.iter().map(|kv| match kv.split_once('=') {
                Some(("settle", v)) => v.parse::<f64>().expect("settle: a number"),
                _ => panic!("unknown option {kv}: settle"),
            });
            let settle = settle.next_back();
            println!("V1 tank at rest, h/dp = {h_dp}, settle {settle:?} (None: the default)");
            println!("ulps  largest displacement over 10 s (dp)");
            for k in ulps {
                println!("{k:>4}  {:.3}", v1_draw(h_dp, k, settle));
            }
        }
        other => panic!("unknown case {other}: t3 or v1"),
    }
}

/// The T3 scene of the `t3` case.
fn t3(preset: &str, options: &[&String], k: i64) -> Scene {
    let mut sc = Scene::t3_with_screens();
    sc.probes.x = (0..11).map(|k| 0.02 + 0.096 * k as f64).collect();
    sc.numerics.preset = Some(preset.into());
    sc = sc.rounding_draw(k);
    for kv in options {
        let (key, v) = kv.split_once('=').expect("KEY=VALUE");
        let v: f64 = v.parse().unwrap_or_else(|_| panic!("{key}: not a number"));
        match key {
            "dt" => {
                sc.numerics.dp = sc.resolved().expect("scene").numerics.dp;
                sc.numerics.preset = None;
                sc.numerics.dt = v;
            }
            "nu" => sc.liquid.nu = v,
            "free_surface" => sc.numerics.free_surface = v,
            "settle" => sc.initial.settle = Some(v),
            _ => panic!("unknown option {key}: dt, nu, free_surface or settle"),
        }
    }
    sc
}

/// One `t3` draw: 10 s at rest, one output line.
fn t3_draw(sc: &Scene, k: i64) {
    let dp = sc.resolved().expect("scene").numerics.dp;
    let mut s = Solver::new(sc).expect("solver");
    let dt = s.dt();
    let (mut next, mut worst, mut fastest) = (0.0, 0.0_f64, 0.0_f64);
    let (mut rms_sum, mut rms_count) = (0.0, 0.0);
    let (mut eta_sum, mut samples) = (vec![0.0; sc.probes.x.len()], 0.0);
    while s.time() < 10.0 - 0.5 * dt {
        s.step(dt, BaseAccel::default()).expect("step");
        if s.time() >= next - 0.5 * dt {
            next += 0.05;
            let eta = s.probe_elevations();
            worst = eta.iter().fold(worst, |w, e| w.max(e.abs()));
            eta_sum.iter_mut().zip(&eta).for_each(|(s, e)| *s += e);
            samples += 1.0;
            if s.time() > 1.0 {
                let (u, w) = s.velocities();
                let sq: f64 = u.iter().chain(w).map(|v| v * v).sum();
                rms_sum += (sq / u.len() as f64).sqrt();
                rms_count += 1.0;
                fastest = fastest.max(s.max_speed());
            }
        }
    }
    let (x, z) = s.positions();
    let (u, w) = s.velocities();
    let depth = sc.tank.depth;
    let mut rows = [(0.0, 0.0); 12];
    for i in 0..x.len() {
        let row = (((depth - z[i]) / dp).max(0.0) as usize).min(rows.len() - 1);
        rows[row].0 += u[i] * u[i] + w[i] * w[i];
        rows[row].1 += 1.0;
    }
    let rows: Vec<String> = rows
        .iter()
        .map(|(sq, n)| format!("{:.1}", 1e3 * (sq / n).sqrt()))
        .collect();
    let mean = eta_sum
        .iter()
        .fold(0.0_f64, |m, s| m.max((s / samples).abs()));
    println!(
        "{k:>4}  {:.4}  {:.4}  {:.2}  {:.1}  {}",
        worst / dp,
        mean / dp,
        1e3 * rms_sum / rms_count,
        1e3 * fastest,
        rows.join(" ")
    );
}

/// One `v1` draw: the largest displacement over 10 s at rest (dp), sampled every 200 steps and
/// at the end.
fn v1_draw(h_dp: f64, k: i64, settle: Option<f64>) -> f64 {
    let mut sc = Scene::hydrostatic_tank(h_dp);
    sc = sc.rounding_draw(k);
    sc.initial.settle = settle;
    let mut s = Solver::new(&sc).expect("solver");
    let (x0, z0) = (s.positions().0.to_vec(), s.positions().1.to_vec());
    let drift = |s: &Solver| {
        let (x, z) = s.positions();
        (0..x.len())
            .map(|i| ((x[i] - x0[i]).powi(2) + (z[i] - z0[i]).powi(2)).sqrt())
            .fold(0.0, f64::max)
    };
    let dt = s.dt();
    let mut max: f64 = 0.0;
    while s.time() < 10.0 - 0.5 * dt {
        s.step(dt, BaseAccel::default()).expect("step");
        if s.steps().is_multiple_of(200) {
            max = max.max(drift(&s));
        }
    }
    max.max(drift(&s)) / sc.numerics.dp
}
