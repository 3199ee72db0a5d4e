//! Structure–TLD co-simulation cases through the packaged FMU (docs/fmu.md, docs/model.md; thesis
//! chapters 3 and 6): any structure / excitation / TLD combination from a scene file (`tld cosim
//! SCENE.toml`) and the driver every case runs on (`tld demo` too): the coupled loop with a
//! progress bar, the RMS/peak report, effective damping (eq. 5.11), squared MAF (eq. 3.17),
//! `history.csv` (units in the headers) and plots.
//!
//! Scene file:
//! ```toml
//! duration = 120.0          # simulated s
//! comm_step = 5e-4          # communication step, s (default: the FMU's dt, 5e-4 s)
//! out = "out/cosim"         # output directory
//! skip = 20.0               # s skipped by RMS/peak/MAF (thesis: 600 s of multi-hour records)
//! record_dt = 0.01          # CSV sample interval, s
//! # fmu = "path/to/TunedLiquidDamper.fmu"  # default: target/fmu/TunedLiquidDamper.fmu
//! [structure]               # tld_cosim::config::StructureConfig
//! kind = "sdof"
//! ms = 4480.0
//! cs = 31.0
//! ks = 55100.0
//! [excitation]              # tld_cosim::config::ExcitationConfig
//! kind = "noise"
//! sigma = 165.0
//! seed = 1
//! [tld]                     # FMU parameters by name (docs/fmu.md), e.g. preset, screens, Cl, dp, scene
//! preset = "standard"
//! screens = "0.4,0.6"
//! ```

use crate::fmu_host::{ensure_fmu, FmuTld, Param};
use crate::plot::{self, Panel, Series};
use crate::table::Table;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tld_cosim::config::{build_structure, ExcitationConfig, StructureConfig};
use tld_cosim::mech::{RectTank, StructureTld};
use tld_cosim::{post, BandLimitedNoise, CoSimulation, NoTld, Structure, TimeHistory, TldModel};

fn d_none() -> ExcitationConfig {
    ExcitationConfig::None
}
fn d_out() -> PathBuf {
    PathBuf::from("out/cosim")
}
fn d_record() -> f64 {
    0.01
}
fn d_true() -> bool {
    true
}

/// The `[tld]` table: FMU parameters by name (docs/fmu.md scalars, `preset`, `screens`, `scene`).
#[derive(Debug, Clone, Default, Deserialize)]
pub struct TldConfig {
    /// `false` runs the bare structure (no FMU; "TLD force switched off").
    #[serde(default = "d_true")]
    pub enabled: bool,
    /// Every other key is an FMU parameter: floats/integers → `fmi2SetReal`, booleans →
    /// `fmi2SetBoolean`, strings → `fmi2SetString`. A relative `scene` path is taken relative to
    /// the scene file.
    #[serde(flatten)]
    pub params: BTreeMap<String, toml::Value>,
}

/// A `tld cosim` scene (see the module doc).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CosimScene {
    /// Structure model.
    pub structure: StructureConfig,
    /// Excitation (force for an SDOF, base motion for a pendulum).
    #[serde(default = "d_none")]
    pub excitation: ExcitationConfig,
    /// FMU parameters.
    #[serde(default)]
    pub tld: TldConfig,
    /// Simulated duration, s.
    pub duration: f64,
    /// Communication step, s (default: the FMU `dt` parameter if given, else 5e-4 s).
    #[serde(default)]
    pub comm_step: Option<f64>,
    /// Output directory.
    #[serde(default = "d_out")]
    pub out: PathBuf,
    /// Seconds skipped at the start by RMS, peaks and spectra (default 15 % of the record).
    #[serde(default)]
    pub skip: Option<f64>,
    /// CSV/plot sample interval, s.
    #[serde(default = "d_record")]
    pub record_dt: f64,
    /// The `.fmu` to load (default: `target/fmu/TunedLiquidDamper.fmu`, packaged if missing).
    #[serde(default)]
    pub fmu: Option<PathBuf>,
}

/// Convert the `[tld]` table into FMU parameters (`base` = directory of the scene file).
pub fn fmu_params(cfg: &TldConfig, base: &Path) -> Result<Vec<(String, Param)>, String> {
    let mut out = Vec::new();
    for (k, v) in &cfg.params {
        let p = match v {
            toml::Value::Float(x) => Param::Real(*x),
            toml::Value::Integer(i) => Param::Real(*i as f64),
            toml::Value::Boolean(b) => Param::Bool(*b),
            toml::Value::String(s)
                if k == "scene" && !s.is_empty() && Path::new(s).is_relative() =>
            {
                let p = base.join(s);
                if !p.is_file() {
                    return Err(format!("[tld] scene: {} not found", p.display()));
                }
                Param::Str(
                    p.canonicalize()
                        .map_err(|e| e.to_string())?
                        .display()
                        .to_string(),
                )
            }
            toml::Value::String(s) => Param::Str(s.clone()),
            other => return Err(format!("[tld] {k}: unsupported value {other}")),
        };
        out.push((k.clone(), p));
    }
    Ok(out)
}

/// What the driver needs to know about the structure for the report.
#[derive(Debug, Clone)]
pub enum Kind {
    /// SDOF `Ms, Cs, Ks`, optionally under band-limited noise (for ζ_eff and the MAF).
    Sdof {
        /// Mass, kg.
        ms: f64,
        /// Damping, N s/m.
        cs: f64,
        /// Stiffness, N/m.
        ks: f64,
        /// The force, if band-limited noise (flat PSD for the analytic bare RMS).
        noise: Option<BandLimitedNoise>,
        /// The TLD's linear mechanical model (docs/model.md), for the MAF overlay, when known.
        mech: Option<Box<RectTank>>,
    },
    /// Pendulum TMD (θ in rad as q).
    Pendulum,
}

/// One co-simulation case of the driver.
pub struct Case {
    /// Title for the report and the plot.
    pub title: String,
    /// Structure with its excitation.
    pub structure: Box<dyn Structure>,
    /// Report kind.
    pub kind: Kind,
    /// FMU parameters (empty = FMU defaults, the T3 tank with screens at 0.4, 0.6).
    pub params: Vec<(String, Param)>,
    /// `false`: bare structure (no FMU).
    pub with_tld: bool,
    /// Simulated duration, s.
    pub duration: f64,
    /// Communication step, s.
    pub comm_step: f64,
    /// Record interval, s.
    pub record_dt: f64,
    /// Seconds skipped by the statistics.
    pub skip: f64,
    /// Output directory.
    pub out: PathBuf,
    /// Show a progress bar.
    pub progress: bool,
}

/// Measured numbers of a finished case.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Wall time of the coupled loop, s.
    pub wall: f64,
    /// Wall seconds per simulated second.
    pub wall_per_sim: f64,
    /// RMS / peak horizontal tank displacement X, m.
    pub x_rms: f64,
    /// See `x_rms`.
    pub x_peak: f64,
    /// RMS / peak absolute horizontal acceleration, m/s².
    pub a_rms: f64,
    /// See `a_rms`.
    pub a_peak: f64,
    /// SDOF under noise: analytic bare-structure RMS displacement / acceleration (eq. 5.11's σ_x).
    pub bare_x_rms: Option<f64>,
    /// See `bare_x_rms`.
    pub bare_a_rms: Option<f64>,
    /// Effective damping ζ_eff, eq. 5.11 (SDOF under noise).
    pub zeta_eff: Option<f64>,
    /// Structural damping ratio ζ_s (SDOF).
    pub zeta_s: Option<f64>,
    /// RMS / peak wave height at the left probe, m.
    pub eta_left_rms: f64,
    /// See `eta_left_rms`.
    pub eta_left_peak: f64,
    /// Peak |eta| over the three probes, m.
    pub eta_peak: f64,
    /// `fluid_inside` at the end (1 = no particle lost).
    pub fluid_inside: f64,
    /// The recorded history.
    pub history: TimeHistory,
}

/// Davenport's expected peak factor `sqrt(2 ln(ν T)) + 0.5772 / sqrt(2 ln(ν T))` of a narrow-band
/// Gaussian process with mean up-crossing rate ν (Hz) over T (s).
pub fn davenport_peak_factor(nu: f64, t: f64) -> f64 {
    let a = (2.0 * (nu * t).max(std::f64::consts::E).ln()).sqrt();
    a + 0.5772 / a
}

fn run_loop<T: TldModel>(case: &mut Case, tld: T) -> Result<(TimeHistory, T, f64), String> {
    let every = (case.record_dt / case.comm_step).round().max(1.0) as usize;
    let structure = std::mem::replace(
        &mut case.structure,
        Box::new(tld_cosim::Sdof::new(1.0, 0.0, 1.0)),
    );
    let mut sim = CoSimulation::new(structure, tld, case.comm_step).with_record_every(every);
    let pb = case
        .progress
        .then(|| crate::progress::bar(case.duration, &case.title));
    let t0 = Instant::now();
    let mut k = 0u64;
    sim.run_until(case.duration, |t| {
        k += 1;
        if k.is_multiple_of(200) {
            if let Some(pb) = &pb {
                pb.set_position((t * 1000.0).round() as u64);
            }
        }
    })?;
    let wall = t0.elapsed().as_secs_f64();
    if let Some(pb) = pb {
        pb.finish_and_clear();
    }
    let (h, s, tld) = sim.into_parts();
    case.structure = s;
    Ok((h, tld, wall))
}

/// Run a case (through the FMU at `fmu` unless `with_tld` is false) and compute the report.
pub fn run_case(case: &mut Case, fmu: &Path) -> Result<Report, String> {
    let (h, wall, fluid) = if case.with_tld {
        let params: Vec<(&str, Param)> = case
            .params
            .iter()
            .map(|(k, v)| (k.as_str(), v.clone()))
            .collect();
        let tld = FmuTld::load(fmu, "tld", &params, false)?;
        let (h, tld, wall) = run_loop(case, tld)?;
        let fluid = tld.fluid_inside()?;
        (h, wall, fluid)
    } else {
        let (h, _, wall) = run_loop(case, NoTld)?;
        (h, wall, 1.0)
    };
    let fs = h.fs();
    let skip = case.skip;
    let x = h.x();
    let a = h.ax();
    let mut r = Report {
        wall,
        wall_per_sim: wall / case.duration,
        x_rms: post::rms(&x, fs, skip),
        x_peak: post::peak(&x, fs, skip),
        a_rms: post::rms(&a, fs, skip),
        a_peak: post::peak(&a, fs, skip),
        eta_left_rms: post::rms(&h.eta(0), fs, skip),
        eta_left_peak: post::peak(&h.eta(0), fs, skip),
        eta_peak: (0..3)
            .map(|i| post::peak(&h.eta(i), fs, skip))
            .fold(0.0, f64::max),
        fluid_inside: fluid,
        ..Default::default()
    };
    if let Kind::Sdof {
        ms, cs, ks, noise, ..
    } = &case.kind
    {
        let zeta_s = cs / (2.0 * (ks * ms).sqrt());
        r.zeta_s = Some(zeta_s);
        if let Some(n) = noise {
            let (f_lo, f_hi) = n.band();
            let (sx, sa) = post::sdof_rms_flat(*ms, *cs, *ks, n.psd_level(), f_lo, f_hi);
            r.bare_x_rms = Some(sx);
            r.bare_a_rms = Some(sa);
            r.zeta_eff = Some(post::effective_damping(zeta_s, sx, r.x_rms));
        }
    }
    r.history = h;
    Ok(r)
}

/// Squared MAF of an SDOF record after `skip`, on 0.2–1.2 Hz ([`post::maf_segment`] segments).
pub struct Maf {
    /// Frequencies, Hz.
    pub f: Vec<f64>,
    /// Eq. 3.17, `Ks² S_XX / S_FF`.
    pub eq317: Vec<f64>,
    /// H1 estimate `Ks² |S_FX|² / S_FF²` (see [`post::maf_squared_h1`]).
    pub h1: Vec<f64>,
    /// Bare structure, analytic.
    pub bare: Vec<f64>,
}

/// The squared MAF (eq. 3.17 and its H1 estimate) of the SDOF record `h` after `skip` seconds.
pub fn maf(h: &TimeHistory, ms: f64, cs: f64, ks: f64, skip: f64) -> Maf {
    let fs = h.fs();
    let i0 = post::skip_index(fs, skip).min(h.len());
    let x = &h.x()[i0..];
    let m = post::maf_estimate(
        x,
        &h.excitation()[i0..],
        fs,
        ks,
        post::maf_segment(x.len(), fs),
    );
    let keep: Vec<usize> = (0..m.f.len())
        .filter(|&i| m.f[i] >= 0.2 && m.f[i] <= 1.2)
        .collect();
    Maf {
        f: keep.iter().map(|&i| m.f[i]).collect(),
        eq317: keep.iter().map(|&i| m.eq317[i]).collect(),
        h1: keep.iter().map(|&i| m.h1[i]).collect(),
        bare: keep
            .iter()
            .map(|&i| bare_maf2(ms, cs, ks, m.f[i]))
            .collect(),
    }
}

/// Squared MAF of the bare SDOF at `f` Hz, `Ks² |H(2 pi f)|²`.
fn bare_maf2(ms: f64, cs: f64, ks: f64, f: f64) -> f64 {
    ks * ks * post::sdof_frf(ms, cs, ks, 2.0 * std::f64::consts::PI * f).norm_sqr()
}

/// `writeln!` into a `String` (which cannot fail).
macro_rules! push_line {
    ($s:expr, $($arg:tt)*) => {
        let _ = writeln!($s, $($arg)*);
    };
}

/// The report of a finished case: wall time, RMS and peaks (beside the analytic bare structure
/// for an SDOF under noise), ζ_eff, wave heights and fluid_inside.
pub fn report_text(case: &Case, r: &Report) -> String {
    let mut s = String::new();
    let pend = matches!(case.kind, Kind::Pendulum);
    push_line!(s, "── {} ──", case.title);
    push_line!(
        s,
        "simulated {:.1} s at communication step {:.1e} s; statistics after t = {:.1} s",
        case.duration,
        case.comm_step,
        case.skip
    );
    push_line!(
        s,
        "wall time {:.1} s = {:.3} wall-s per simulated s",
        r.wall,
        r.wall_per_sim
    );
    let bare_t = case.duration - case.skip;
    match (r.bare_x_rms, r.bare_a_rms) {
        (Some(bx), Some(ba)) => {
            let f_s = match case.kind {
                Kind::Sdof { ms, ks, .. } => (ks / ms).sqrt() / (2.0 * std::f64::consts::PI),
                _ => 0.0,
            };
            let pf = davenport_peak_factor(f_s, bare_t);
            push_line!(
                s,
                "{:<28} {:>14} {:>14} {:>14}",
                "",
                "with TLD",
                "bare (analytic)",
                "ratio"
            );
            push_line!(
                s,
                "{:<28} {:>14.4e} {:>14.4e} {:>14.3}",
                "RMS displacement X [m]",
                r.x_rms,
                bx,
                r.x_rms / bx
            );
            push_line!(
                s,
                "{:<28} {:>14.4e} {:>14.4e} {:>14.3}",
                "peak displacement X [m]",
                r.x_peak,
                pf * bx,
                r.x_peak / (pf * bx)
            );
            push_line!(
                s,
                "{:<28} {:>14.4e} {:>14.4e} {:>14.3}",
                "RMS acceleration [m/s2]",
                r.a_rms,
                ba,
                r.a_rms / ba
            );
            push_line!(
                s,
                "{:<28} {:>14.4e} {:>14.4e} {:>14.3}",
                "peak acceleration [m/s2]",
                r.a_peak,
                pf * ba,
                r.a_peak / (pf * ba)
            );
            push_line!(s, "(bare peaks: Davenport expected peak factor {pf:.2} × analytic RMS over {bare_t:.0} s)");
        }
        _ => {
            let what = if pend { "tank" } else { "structure" };
            push_line!(
                s,
                "RMS / peak {what} displacement X [m]      {:.4e} / {:.4e}",
                r.x_rms,
                r.x_peak
            );
            push_line!(
                s,
                "RMS / peak {what} acceleration ax [m/s2]  {:.4e} / {:.4e}",
                r.a_rms,
                r.a_peak
            );
        }
    }
    if let (Some(z), Some(zs)) = (r.zeta_eff, r.zeta_s) {
        push_line!(
            s,
            "effective damping ζ_eff (eq. 5.11) = {:.3} %  (structure alone ζ_s = {:.3} %)",
            100.0 * z,
            100.0 * zs
        );
    }
    if case.with_tld {
        push_line!(s, "wave height eta_left RMS / peak [m]  {:.4e} / {:.4e}; max |eta| over the probes {:.4e} m", r.eta_left_rms, r.eta_left_peak, r.eta_peak);
        push_line!(s, "fluid_inside at the end: {:.4}", r.fluid_inside);
    }
    s
}

/// Write `history.csv` (units in the headers), `history.svg` and, for an SDOF under noise,
/// `maf.csv` and `maf.svg` into `case.out`; returns the written files.
pub fn write_outputs(case: &Case, r: &Report) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(&case.out).map_err(|e| format!("{}: {e}", case.out.display()))?;
    let h = &r.history;
    let pend = matches!(case.kind, Kind::Pendulum);
    let exc = if pend { "Xg [m]" } else { "F_ext [N]" };
    let mut t = Table::new(&[
        "t [s]",
        // the generalised coordinate: the pendulum angle, or the SDOF displacement (= X)
        if pend { "theta [rad]" } else { "q [m]" },
        "X [m]",
        "Xd [m/s]",
        "Z [m]",
        "ax [m/s2]",
        "az [m/s2]",
        exc,
        "Fx [N]",
        "Fz [N]",
        "eta_left [m]",
        "eta_center [m]",
        "eta_right [m]",
    ]);
    for i in 0..h.len() {
        let s = &h.s[i];
        let o = &h.tld[i];
        t.push(vec![
            h.t[i],
            s.q,
            s.x,
            s.xd,
            s.z,
            s.ax,
            s.az,
            s.excitation,
            o.fx,
            o.fz,
            o.eta[0],
            o.eta[1],
            o.eta[2],
        ]);
    }
    let csv = case.out.join("history.csv");
    t.write(&csv)?;
    let mut written = vec![csv];
    let tx: Vec<(f64, f64)> = h.t.iter().zip(&h.s).map(|(t, s)| (*t, s.x)).collect();
    let tf: Vec<(f64, f64)> = h.t.iter().zip(&h.tld).map(|(t, o)| (*t, o.fx)).collect();
    let te: Vec<(f64, f64)> =
        h.t.iter()
            .zip(&h.tld)
            .map(|(t, o)| (*t, o.eta[0]))
            .collect();
    let mut panels = vec![Panel {
        title: &case.title,
        x_label: "t [s]",
        y_label: "X [m]",
        log_y: false,
        series: vec![Series {
            label: "X (tank displacement)",
            points: tx,
            markers: false,
        }],
    }];
    let tex: Vec<(f64, f64)> =
        h.t.iter()
            .zip(&h.s)
            .map(|(t, s)| (*t, s.excitation))
            .collect();
    panels.push(Panel {
        title: "TLD force and excitation",
        x_label: "t [s]",
        y_label: if pend { "Fx [N]; Xg [mm]" } else { "force [N]" },
        log_y: false,
        series: vec![
            Series {
                label: "Fx (TLD)",
                points: tf,
                markers: false,
            },
            Series {
                label: if pend { "Xg [mm]" } else { "F_ext" },
                points: if pend {
                    tex.iter().map(|p| (p.0, 1e3 * p.1)).collect()
                } else {
                    tex
                },
                markers: false,
            },
        ],
    });
    panels.push(Panel {
        title: "wave height",
        x_label: "t [s]",
        y_label: "eta_left [m]",
        log_y: false,
        series: vec![Series {
            label: "eta_left",
            points: te,
            markers: false,
        }],
    });
    if let Kind::Sdof {
        ms,
        cs,
        ks,
        noise: Some(noise),
        mech,
    } = &case.kind
    {
        let (ms, cs, ks) = (*ms, *cs, *ks);
        let m = maf(h, ms, cs, ks, case.skip);
        // the linear mechanical model under the same flat force spectrum (random-amplitude
        // screen damping, docs/model.md)
        let model = mech.as_ref().map(|tank| {
            let sys = StructureTld {
                ms,
                cs,
                ks,
                tank: (**tank).clone(),
                n_tanks: 1.0,
            };
            let zeta = sys.random_response(noise.psd_level(), 0.2, 1.2).zeta_tld;
            (sys, zeta)
        });
        let mut header = vec![
            "f [Hz]",
            "MAF2 eq. 3.17 Sxx/Sff [1]",
            "MAF2 H1 |Sfx/Sff|^2 [1]",
            "MAF2 bare analytic [1]",
        ];
        if model.is_some() {
            header.push("MAF2 linear mechanical model [1]");
        }
        let mut mt = Table::new(&header);
        for i in 0..m.f.len() {
            let mut row = vec![m.f[i], m.eq317[i], m.h1[i], m.bare[i]];
            if let Some((sys, zeta)) = &model {
                row.push(sys.maf_squared(m.f[i], *zeta));
            }
            mt.push(row);
        }
        mt.write(&case.out.join("maf.csv"))?;
        let fine = |g: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
            (0..=4000)
                .map(|i| {
                    let fq = 0.2 + 1.0 * i as f64 / 4000.0;
                    (fq, g(fq))
                })
                .collect()
        };
        let mut series = vec![
            Series {
                label: "with TLD, eq. 3.17 (Welch)",
                points: m.f.iter().copied().zip(m.eq317.iter().copied()).collect(),
                markers: false,
            },
            Series {
                label: "with TLD, H1 estimate",
                points: m.f.iter().copied().zip(m.h1.iter().copied()).collect(),
                markers: false,
            },
            Series {
                label: "bare structure (analytic)",
                points: fine(&|fq| bare_maf2(ms, cs, ks, fq)),
                markers: false,
            },
        ];
        if let Some((sys, zeta)) = &model {
            series.push(Series {
                label: "linear mechanical model of the TLD",
                points: fine(&|fq| sys.maf_squared(fq, *zeta)),
                markers: false,
            });
        }
        let maf_panel = Panel {
            title: "squared mechanical admittance |H(f)|² (eq. 3.17)",
            x_label: "f [Hz]",
            y_label: "|H|² [1]",
            log_y: true,
            series,
        };
        plot::write(&case.out.join("maf.svg"), std::slice::from_ref(&maf_panel))?;
        panels.push(maf_panel);
        written.extend([case.out.join("maf.csv"), case.out.join("maf.svg")]);
    }
    let svg = case.out.join("history.svg");
    plot::write(&svg, &panels)?;
    written.insert(1, svg);
    Ok(written)
}

/// A priori cost estimate, wall-s per simulated s, for a preset (measured T3 costs: `tld bench`;
/// `fine` and `accurate` about twice `standard`, docs/accuracy-cost.md).
pub fn cost_estimate(preset: Option<&str>) -> (f64, f64) {
    match preset {
        Some("draft") => (0.2, 0.6),
        Some("fine" | "accurate") => (2.0, 4.0),
        _ => (1.0, 2.0),
    }
}

/// A case read from a scene file, with the FMU it runs through.
pub struct CosimSetup {
    /// The case.
    pub case: Case,
    /// The `.fmu` (empty when the TLD is disabled).
    pub fmu: PathBuf,
    /// The `[tld]` preset, if any (for [`cost_estimate`]).
    pub preset: Option<String>,
}

/// Read a `tld cosim` scene file (module doc) into a case; the FMU is the scene's `fmu` or
/// `target/fmu/TunedLiquidDamper.fmu`, packaged when missing or when `rebuild`.
pub fn load_scene(path: &Path, rebuild: bool) -> Result<CosimSetup, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let sc: CosimScene = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let params = fmu_params(&sc.tld, base)?;
    let structure = build_structure(&sc.structure, &sc.excitation)?;
    let kind = match (&sc.structure, &sc.excitation) {
        (StructureConfig::Sdof { ms, cs, ks, .. }, e) => Kind::Sdof {
            ms: *ms,
            cs: *cs,
            ks: *ks,
            noise: e.noise(),
            // the FMU default tank (T3 with its screens) unless the [tld] table changes more than
            // the resolution
            mech: params
                .iter()
                .all(|(k, _)| matches!(k.as_str(), "preset" | "dp" | "dt"))
                .then(|| Box::new(RectTank::tait_t3())),
        },
        (StructureConfig::Pendulum { .. }, _) => Kind::Pendulum,
    };
    let comm_step = sc
        .comm_step
        .unwrap_or_else(|| match params.iter().find(|(k, _)| k == "dt") {
            Some((_, Param::Real(dt))) => *dt,
            _ => 5e-4,
        });
    if !(sc.duration > 0.0 && comm_step > 0.0) {
        return Err("need duration > 0 and comm_step > 0".into());
    }
    let preset = params.iter().find_map(|(k, v)| match (k.as_str(), v) {
        ("preset", Param::Str(s)) => Some(s.clone()),
        _ => None,
    });
    let fmu = match (&sc.fmu, sc.tld.enabled) {
        (_, false) => PathBuf::new(),
        (Some(f), true) => base.join(f),
        (None, true) => ensure_fmu(rebuild)?,
    };
    let case = Case {
        title: format!("tld cosim {}", path.display()),
        structure,
        kind,
        params,
        with_tld: sc.tld.enabled,
        duration: sc.duration,
        comm_step,
        record_dt: sc.record_dt,
        skip: sc.skip.unwrap_or(0.15 * sc.duration).min(sc.duration * 0.9),
        out: sc.out.clone(),
        progress: true,
    };
    Ok(CosimSetup { case, fmu, preset })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped example scenes parse and build their structures (no FMU run).
    #[test]
    fn example_scenes_parse() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        for name in ["cosim_sdof_random.toml", "cosim_pendulum.toml"] {
            let p = root.join(name);
            let sc: CosimScene = toml::from_str(&std::fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            build_structure(&sc.structure, &sc.excitation)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let params = fmu_params(&sc.tld, &root).unwrap();
            assert!(!params.is_empty());
            assert!(sc.duration > 0.0);
        }
    }
}
