//! `tld bench --peer splishsplash`: the project beside a registry peer on the same tank, so that
//! anyone can check the speed claim on their own machine (docs/performance.md).
//!
//! The peer is SPlisHSPlasH's DFSPH from PyPI (`pysplishsplash`), driven by
//! `bench/splishsplash_tank.py` (embedded in the binary) in 2-D mode on the T3 tank: L, h, H, dp,
//! dt, ν and the resonant sway X0/L = 0.005 of `tld bench`, the same warm-up and the same timed
//! simulated seconds. Each round runs, one after the other, the project through the packaged FMU
//! (`tld bench --fmu`), the peer and the project's solver directly (`tld bench`), each in a child
//! process with the same thread count (`RAYON_NUM_THREADS` for the project, `OMP_NUM_THREADS` for
//! the peer): A B A B, so that each ratio compares two runs taken seconds apart. The order turns
//! by one from round to round ([`order`]), so over three rounds each code runs once first, once
//! second and once third, and none always follows another. Each child times its own steps after
//! the warm-up, so start-up and set-up are not in the figures. Besides the median of the rounds'
//! ratios, the summary gives the ratio of each code's fastest run ([`fastest`]): on a machine
//! shared with other tenants a run is slowed, never sped up, by what else runs.
//!
//! The peer has no damping screens: the project runs its FMU default (T3 with two screens, which
//! cost it ~0.2 wall-s per simulated s), so the ratio is the project's handicap, not its gain.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The peer's driver script (the project's own code; the peer itself comes from PyPI).
const SPLISHSPLASH_SCRIPT: &str = include_str!("../bench/splishsplash_tank.py");

/// The PyPI package and version of the peer.
pub const SPLISHSPLASH_PACKAGE: &str = "pysplishsplash==2.19.0";

/// The registry peers `--peer` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Peer {
    /// SPlisHSPlasH DFSPH (PyPI `pysplishsplash` 2.19).
    SplishSplash,
}

impl std::str::FromStr for Peer {
    type Err = String;
    fn from_str(s: &str) -> Result<Peer, String> {
        match s {
            "splishsplash" | "SPlisHSPlasH" => Ok(Peer::SplishSplash),
            _ => Err(format!("--peer: unknown peer '{s}' (known: splishsplash)")),
        }
    }
}

/// The tank and motion both codes run (T3 at defaults, resonant sway).
#[derive(Clone, Debug, PartialEq)]
pub struct Tank {
    /// Length L (m).
    pub length: f64,
    /// Still depth h (m).
    pub depth: f64,
    /// Wall height H (m).
    pub height: f64,
    /// Particle spacing (m).
    pub dp: f64,
    /// Time step (s).
    pub dt: f64,
    /// Kinematic viscosity (m²/s).
    pub nu: f64,
    /// Density (kg/m³).
    pub rho: f64,
    /// Gravity (m/s²).
    pub g: f64,
    /// Sway amplitude X0 of X0 sin(ω t) (m).
    pub x0: f64,
    /// Sway frequency ω (rad/s): the first sloshing mode.
    pub omega: f64,
}

impl Tank {
    /// The tank of `tld bench` (T3 defaults) with X0 = `x0_l` L at ω1.
    pub fn of(scene: &tld_solver::Scene, x0_l: f64) -> Tank {
        Tank {
            length: scene.tank.length,
            depth: scene.tank.depth,
            height: scene.tank.height,
            dp: scene.numerics.dp,
            dt: scene.numerics.dt,
            nu: scene.liquid.nu,
            rho: scene.liquid.rho,
            g: scene.liquid.g,
            x0: x0_l * scene.tank.length,
            omega: crate::mechanical::omega1(scene),
        }
    }
}

/// What one side-by-side benchmark runs.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The peer.
    pub peer: Peer,
    /// Thread counts, each benchmarked in its own rounds.
    pub threads: Vec<usize>,
    /// Rounds per thread count (each: FMU, peer, direct).
    pub rounds: usize,
    /// Timed simulated seconds per run (after a 0.2 s warm-up).
    pub duration: f64,
    /// The Python that has the peer installed.
    pub python: PathBuf,
    /// The `tld` executable for the project's runs.
    pub tld: PathBuf,
    /// The tank.
    pub tank: Tank,
}

/// One timed run: wall seconds per simulated second and fluid particle-steps per wall second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Wall seconds per simulated second.
    pub wall_per_sim: f64,
    /// Fluid particle-steps per wall second.
    pub particle_steps_per_s: f64,
}

/// Which code a run timed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The project through the packaged FMU (`tld bench --fmu`).
    Fmu,
    /// The peer.
    Peer,
    /// The project's solver directly (`tld bench`).
    Direct,
}

impl Side {
    fn name(self) -> &'static str {
        match self {
            Side::Fmu => "FMU",
            Side::Peer => "peer",
            Side::Direct => "direct",
        }
    }

    /// Its letter in the order column.
    fn letter(self) -> &'static str {
        match self {
            Side::Fmu => "F",
            Side::Peer => "P",
            Side::Direct => "D",
        }
    }
}

/// The default Python environment of the peer: `<target>/bench-venv`.
pub fn default_venv() -> PathBuf {
    tld_package::target_dir().join("bench-venv")
}

/// The Python of `venv`, creating the environment with `python3 -m venv` and installing the peer
/// from PyPI with pip when it does not have it yet.
pub fn ensure_peer_python(venv: &Path, peer: Peer) -> Result<PathBuf, String> {
    let Peer::SplishSplash = peer;
    let python = venv.join("bin").join("python");
    let has_peer = |py: &Path| {
        Command::new(py)
            .args([
                "-c",
                "import importlib.util as u, sys; sys.exit(u.find_spec('pysplishsplash') is None)",
            ])
            .status()
            .is_ok_and(|s| s.success())
    };
    if python.is_file() && has_peer(&python) {
        return Ok(python);
    }
    let run = |cmd: &mut Command, what: &str| -> Result<(), String> {
        eprintln!("{what}");
        let st = cmd.status().map_err(|e| format!("{what}: {e}"))?;
        if st.success() {
            Ok(())
        } else {
            Err(format!("{what}: failed ({st})"))
        }
    };
    if !python.is_file() {
        let base = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
        run(
            Command::new(&base).arg("-m").arg("venv").arg(venv),
            &format!("creating {} with {base} -m venv", venv.display()),
        )?;
    }
    run(
        Command::new(&python).args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            SPLISHSPLASH_PACKAGE,
        ]),
        &format!("installing {SPLISHSPLASH_PACKAGE} into {}", venv.display()),
    )?;
    if !has_peer(&python) {
        return Err(format!(
            "{SPLISHSPLASH_PACKAGE} installed into {} but not importable (its wheels are for \
             CPython 3.8-3.12 on x86-64 Linux, Windows and macOS; PYTHON=python3.11 picks the \
             interpreter)",
            venv.display()
        ));
    }
    Ok(python)
}

/// The peer's driver script, written next to its Python environment (it re-runs itself once to
/// preload the wheel's own GL libraries, so it must be a file).
pub fn peer_script(venv: &Path) -> Result<PathBuf, String> {
    let path = venv.join("splishsplash_tank.py");
    if std::fs::read_to_string(&path).ok().as_deref() != Some(SPLISHSPLASH_SCRIPT) {
        std::fs::write(&path, SPLISHSPLASH_SCRIPT)
            .map_err(|e| format!("writing {}: {e}", path.display()))?;
    }
    Ok(path)
}

/// The command of one run of `side` at `threads` threads (`script`: the peer's driver).
pub fn command(plan: &Plan, side: Side, threads: usize, script: &Path) -> Command {
    let t = &plan.tank;
    let dur = plan.duration.to_string();
    let mut c;
    match side {
        Side::Peer => {
            c = Command::new(&plan.python);
            c.arg(script);
            for (k, v) in [
                ("--length", t.length),
                ("--depth", t.depth),
                ("--height", t.height),
                ("--dp", t.dp),
                ("--dt", t.dt),
                ("--nu", t.nu),
                ("--rho", t.rho),
                ("--g", t.g),
                ("--omega", t.omega),
                ("--x0", t.x0),
                ("--warmup", 0.2),
            ] {
                c.arg(k).arg(v.to_string());
            }
            c.arg("--duration").arg(&dur);
            c.env("OMP_NUM_THREADS", threads.to_string());
        }
        Side::Fmu => {
            c = Command::new(&plan.tld);
            c.args([
                "bench",
                "--fmu",
                "--no-rebuild",
                "--json",
                "--duration",
                &dur,
            ]);
            c.env("RAYON_NUM_THREADS", threads.to_string());
        }
        Side::Direct => {
            c = Command::new(&plan.tld);
            c.args(["bench", "--json", "--duration", &dur, "--threads"]);
            c.arg(threads.to_string());
            c.env("RAYON_NUM_THREADS", threads.to_string());
        }
    }
    c
}

/// A command line as a shell would read it (for `--dry-run` and error messages).
pub fn show(c: &Command) -> String {
    let env: Vec<String> = c
        .get_envs()
        .filter_map(|(k, v)| Some(format!("{}={}", k.to_str()?, v?.to_str()?)))
        .collect();
    let args: Vec<String> = std::iter::once(c.get_program())
        .chain(c.get_args())
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    [env, args].concat().join(" ")
}

/// Run `c` and read the `wall_per_sim` and `particle_steps_per_s` of the JSON line it prints last.
fn timed(c: &mut Command) -> Result<Timing, String> {
    let out = c.output().map_err(|e| format!("{}: {e}", show(c)))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'))
        .ok_or_else(|| {
            format!(
                "{} ({}) printed no result: {}",
                show(c),
                out.status,
                String::from_utf8_lossy(&out.stderr)
                    .lines()
                    .rev()
                    .take(8)
                    .collect::<Vec<_>>()
                    .join(" | ")
            )
        })?;
    let v: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("{}: {e}: {line}", show(c)))?;
    let get = |k: &str| {
        v.get(k)
            .and_then(serde_json::Value::as_f64)
            .ok_or_else(|| format!("{}: no number '{k}' in {line}", show(c)))
    };
    Ok(Timing {
        wall_per_sim: get("wall_per_sim")?,
        particle_steps_per_s: get("particle_steps_per_s")?,
    })
}

/// The 1-minute load average (`/proc/loadavg`), if the system has one.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The order of the runs in round `round` (from 0): FMU, peer, direct, turned by one each round.
pub fn order(round: usize) -> [Side; 3] {
    let mut o = [Side::Fmu, Side::Peer, Side::Direct];
    o.rotate_left(round % 3);
    o
}

/// One round at one thread count: the FMU, the peer and the direct solver, with the load average
/// at its start.
#[derive(Clone, Debug)]
pub struct Round {
    /// Thread count.
    pub threads: usize,
    /// 1-minute load average before the round.
    pub load: Option<f64>,
    /// The order the three ran in ([`order`]).
    pub order: [Side; 3],
    /// The project through the FMU.
    pub fmu: Timing,
    /// The peer.
    pub peer: Timing,
    /// The project's solver directly.
    pub direct: Timing,
}

impl Round {
    /// How many times faster than the peer the project is through the FMU and directly
    /// (peer wall-s per simulated s over the project's).
    pub fn ratios(&self) -> (f64, f64) {
        (
            self.peer.wall_per_sim / self.fmu.wall_per_sim,
            self.peer.wall_per_sim / self.direct.wall_per_sim,
        )
    }

    /// The order as letters, e.g. "F P D".
    pub fn order_letters(&self) -> String {
        self.order.map(Side::letter).join(" ")
    }
}

/// The fastest run of each code over `rounds` (smallest wall-s per simulated s): FMU, peer,
/// direct; NaN when `rounds` is empty.
pub fn fastest<'a>(rounds: impl IntoIterator<Item = &'a Round>) -> (f64, f64, f64) {
    rounds
        .into_iter()
        .fold((f64::NAN, f64::NAN, f64::NAN), |(f, p, d), r| {
            (
                f.min(r.fmu.wall_per_sim),
                p.min(r.peer.wall_per_sim),
                d.min(r.direct.wall_per_sim),
            )
        })
}

/// Run the plan: for each thread count, `rounds` rounds of FMU, peer and direct in the [`order`]
/// of the round; `each` sees every finished round (to print it as it comes).
pub fn run(plan: &Plan, mut each: impl FnMut(&Round)) -> Result<Vec<Round>, String> {
    let script = peer_script(
        plan.python
            .parent()
            .and_then(Path::parent)
            .unwrap_or(Path::new(".")),
    )?;
    let mut rounds = Vec::new();
    for &threads in &plan.threads {
        for k in 0..plan.rounds {
            let load = load_average();
            let order = order(k);
            let mut timing = [None; 3];
            for side in order {
                let t = timed(&mut command(plan, side, threads, &script))
                    .map_err(|e| format!("{} run: {e}", side.name()))?;
                timing[side as usize] = Some(t);
            }
            let [Some(fmu), Some(peer), Some(direct)] = timing else {
                unreachable!("every side runs once in a round");
            };
            let r = Round {
                threads,
                load,
                order,
                fmu,
                peer,
                direct,
            };
            each(&r);
            rounds.push(r);
        }
    }
    Ok(rounds)
}

/// The median of `v` (the mean of the middle two for an even count); NaN when empty.
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Plan {
        Plan {
            peer: Peer::SplishSplash,
            threads: vec![1, 2],
            rounds: 2,
            duration: 3.0,
            python: "/venv/bin/python".into(),
            tld: "/bin/tld".into(),
            tank: Tank::of(&tld_solver::Scene::t3_with_screens(), 0.005),
        }
    }

    #[test]
    fn the_three_runs_share_the_tank_duration_and_threads() {
        let p = plan();
        let script = Path::new("/venv/splishsplash_tank.py");
        let peer = show(&command(&p, Side::Peer, 2, script));
        for part in [
            "OMP_NUM_THREADS=2",
            "--length 0.966",
            "--depth 0.119",
            "--height 0.42",
            "--dp 0.007",
            "--dt 0.0005",
            "--nu 0.000001",
            "--x0 0.00483",
            "--warmup 0.2",
            "--duration 3",
        ] {
            assert!(peer.contains(part), "{part} not in {peer}");
        }
        let fmu = show(&command(&p, Side::Fmu, 2, script));
        assert!(
            fmu.contains("RAYON_NUM_THREADS=2")
                && fmu.contains("--fmu --no-rebuild --json --duration 3"),
            "{fmu}"
        );
        let direct = show(&command(&p, Side::Direct, 1, script));
        assert!(
            direct.contains("RAYON_NUM_THREADS=1") && direct.contains("--threads 1"),
            "{direct}"
        );
        assert_eq!("splishsplash".parse::<Peer>(), Ok(Peer::SplishSplash));
        assert!("lammps".parse::<Peer>().unwrap_err().contains("--peer"));
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
    }

    #[test]
    fn over_three_rounds_each_code_runs_once_in_each_place() {
        for place in 0..3 {
            let mut sides: Vec<usize> = (0..3).map(|k| order(k)[place] as usize).collect();
            sides.sort();
            assert_eq!(sides, [0, 1, 2], "place {place}");
        }
        assert_eq!(order(3), order(0));
        let t = |w| Timing {
            wall_per_sim: w,
            particle_steps_per_s: 1.0,
        };
        let round = |f, p, d| Round {
            threads: 1,
            load: None,
            order: order(0),
            fmu: t(f),
            peer: t(p),
            direct: t(d),
        };
        let rounds = [round(0.9, 8.0, 0.6), round(0.6, 9.0, 0.7)];
        assert_eq!(fastest(&rounds), (0.6, 8.0, 0.6));
        assert_eq!(rounds[1].order_letters(), "F P D");
        assert!(fastest(&[]).0.is_nan());
    }
}
