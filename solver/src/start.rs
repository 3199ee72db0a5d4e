//! The equilibrium start (scene `initial.settle`): the run begins from the discrete
//! equilibrium of the liquid at rest, not from the square start lattice.
//!
//! The square lattice is not an equilibrium of the discrete operators: from it the surface row
//! and the near-wall columns relax by up to 2.5 dp in the first seconds at h/dp = 1.4, and at
//! h/dp = 1.2 the lattice is unstable (docs/investigations/v1-max-drift.md). The settling run
//! steps the liquid at rest with its velocities damped (time constant [`SETTLE_DAMPING`]); the
//! solver then starts from the settled positions and pressures with zero velocities, the clock
//! at 0 and the forces of the liquid at rest.
//!
//! The settled arrangement depends only on the liquid at rest — tank, liquid, numerics, walls,
//! containment and the initial condition, not on screens (no force on a liquid at rest), probes
//! or excitation — so it is computed once per process for each such combination and cached
//! (the last [`CACHE_ENTRIES`] of them): further instances of the same scene (an FMU's
//! instantiate or reset, a sweep's points) start at once, with the same bits.
//!
//! A settled liquid can also be kept as a file, a [`StoredStart`] (docs/fmu.md#stored-starts):
//! [`crate::Solver::stored_start`] writes one, [`load`] puts the one of a scene from a
//! directory into the cache, so a new process starts that scene at once too. The FMU package
//! ships those of its default scene at every preset in `resources/start/`.

use crate::checksum::checksum;
use crate::fluid::FluidState;
use crate::scene::Scene;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Velocity damping time constant of the settling run, s. Measured on the V1 tank: 0.1 s damps
/// the surface row's slow creep as well and leaves it unfinished (0.6–0.8 dp drift after the
/// settle); 0.5 s lets it finish.
pub const SETTLE_DAMPING: f64 = 0.5;

/// Settled arrangements kept per process.
pub const CACHE_ENTRIES: usize = 8;

/// The liquid after the settling run: what a settled solver starts from.
pub(crate) struct Settled {
    /// The fluid particles: positions, pressures and the predicted positions of the last
    /// settling step (velocities are not kept: a settled start is at rest).
    pub fluid: FluidState,
    /// Positions at which the candidate lists were built, x (m): with them the lists of the
    /// start are those of the settling run's end.
    pub candidate_x: Vec<f64>,
    /// As [`Settled::candidate_x`], z (m).
    pub candidate_z: Vec<f64>,
}

static CACHE: Mutex<Vec<(u64, Arc<Settled>)>> = Mutex::new(Vec::new());

/// The parts of a scene that shape its liquid at rest, with the settling time, as a key, and
/// the scene of the settling run (those parts only, no probes, no settle of its own, stepping
/// at [`Scene::settle_dt`]). `scene` is resolved: its preset's values are in place, so the
/// settling scene names none (a preset and the same values given one by one settle alike).
pub(crate) fn key(scene: &Scene, duration: f64) -> (u64, Scene) {
    let mut s = Scene {
        tank: scene.tank.clone(),
        liquid: scene.liquid.clone(),
        numerics: scene.numerics.clone(),
        walls: scene.walls.clone(),
        containment: scene.containment.clone(),
        initial: scene.initial.clone(),
        ..Scene::default()
    };
    s.probes.x.clear();
    s.numerics.dt = scene.settle_dt();
    s.numerics.preset = None;
    s.initial.settle = Some(0.0);
    (key_of(&s.to_toml(), duration), s)
}

/// The key of a settling scene's TOML text and the settling time.
fn key_of(settling_toml: &str, duration: f64) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    settling_toml.hash(&mut h);
    duration.to_bits().hash(&mut h);
    h.finish()
}

/// The cached settled liquid of key `k`, if any.
pub(crate) fn lookup(k: u64) -> Option<Arc<Settled>> {
    let cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    cache.iter().find(|(c, _)| *c == k).map(|(_, s)| s.clone())
}

/// Keep the settled liquid of key `k` (the oldest of [`CACHE_ENTRIES`] makes room).
pub(crate) fn remember(k: u64, st: Settled) -> Arc<Settled> {
    let st = Arc::new(st);
    let mut cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    if !cache.iter().any(|(c, _)| *c == k) {
        if cache.len() >= CACHE_ENTRIES {
            cache.remove(0);
        }
        cache.push((k, st.clone()));
    }
    st
}

/// A settled start as bytes, for a file: the settling scene (TOML text) and time it was settled
/// for, and the settled liquid. The file name ([`StoredStart::name`]) is the key of the scene;
/// [`load`] takes a file only if its scene is the one asked for, and refuses a damaged one.
///
/// Format (little-endian): the 8 bytes `TLDSTART`, the format version (u32), the fingerprint
/// of the solver's source that settled it (16 hex digits, [`SOURCE`]), the TOML text (u64
/// length, bytes), the settling time (f64, s), the particle count n (u64), then n f64
/// each of x, z, P, x*, z* and the candidate lists' x and z (m, Pa), and last the
/// [`checksum`] of every byte before it (u64).
#[derive(Clone, Debug, PartialEq)]
pub struct StoredStart {
    /// File name: the key of the scene, `<16 hex digits>.start`.
    pub name: String,
    /// The file's bytes.
    pub bytes: Vec<u8>,
}

/// The file's first bytes.
const MAGIC: &[u8; 8] = b"TLDSTART";
/// Version of the stored start's format.
const FORMAT_VERSION: u32 = 1;

/// The fingerprint of this build's solver source (a hash of `solver/src/` and its
/// `Cargo.toml`, from `build.rs`): a stored start is taken only by a build of the code that
/// settled it, since other code settles to other bits.
pub const SOURCE: &str = env!("TLD_SOLVER_SOURCE");

/// The file name of the stored start of key `k`.
fn file_name(k: u64) -> String {
    format!("{k:016x}.start")
}

/// The key and settling scene of `scene`'s equilibrium start: None when it starts from the
/// lattice (no settle) or is not a valid scene.
fn settling(scene: &Scene) -> Option<(u64, Scene, f64)> {
    let s = scene.resolved().ok()?;
    let duration = s.initial.settle_time(s.numerics.pressure);
    (duration > 0.0).then(|| {
        let (k, bare) = key(&s, duration);
        (k, bare, duration)
    })
}

/// The file name of `scene`'s stored start (the key of its liquid at rest): None when it starts
/// from the lattice or is not a valid scene. Scenes of the same name settle to the same bits.
pub fn stored_name(scene: &Scene) -> Option<String> {
    settling(scene).map(|(k, _, _)| file_name(k))
}

impl StoredStart {
    /// The stored form of the settled liquid `st` of the settling scene `bare` (as [`key`]
    /// gives it) after `duration` s.
    pub(crate) fn new(bare: &Scene, duration: f64, st: &Settled) -> StoredStart {
        let toml = bare.to_toml();
        let f = &st.fluid;
        let arrays: [&[f64]; 7] = [
            &f.x,
            &f.z,
            &f.pressure,
            &f.predicted_x,
            &f.predicted_z,
            &st.candidate_x,
            &st.candidate_z,
        ];
        let n = f.len();
        let mut b = Vec::with_capacity(56 + toml.len() + 56 * n);
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        b.extend_from_slice(SOURCE.as_bytes());
        b.extend_from_slice(&(toml.len() as u64).to_le_bytes());
        b.extend_from_slice(toml.as_bytes());
        b.extend_from_slice(&duration.to_le_bytes());
        b.extend_from_slice(&(n as u64).to_le_bytes());
        for a in arrays {
            a.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
        }
        let sum = checksum(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        StoredStart {
            name: file_name(key_of(&toml, duration)),
            bytes: b,
        }
    }

    /// Write the file into `dir` (created if missing) under [`StoredStart::name`]: to a
    /// temporary name, then renamed, so that a concurrent process never reads half a file. The
    /// path written; an error names the directory and the reason.
    pub fn write_to(&self, dir: &Path) -> Result<PathBuf, String> {
        let path = dir.join(&self.name);
        let tmp = dir.join(format!(".{}.{}.tmp", self.name, std::process::id()));
        std::fs::create_dir_all(dir)
            .and_then(|_| std::fs::write(&tmp, &self.bytes))
            .and_then(|_| std::fs::rename(&tmp, &path))
            .map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(path)
    }

    /// The settling scene's TOML text, the settling time and the settled liquid, with every
    /// check of the format (magic, version, sizes, checksum).
    fn decode(bytes: &[u8]) -> Result<(String, f64, Settled), String> {
        let body_len = bytes
            .len()
            .checked_sub(8)
            .filter(|&n| n >= 12 && &bytes[..8] == MAGIC)
            .ok_or("not a stored start (no TLDSTART header)")?;
        let (body, sum) = bytes.split_at(body_len);
        let mut r = Reader { b: body, pos: 8 };
        let version = u32::from_le_bytes(r.take(4)?.try_into().unwrap());
        if version != FORMAT_VERSION {
            return Err(format!(
                "format version {version}, this build reads {FORMAT_VERSION}"
            ));
        }
        if checksum(body).to_le_bytes() != sum {
            return Err("checksum mismatch: the file is damaged".into());
        }
        let source = r.take(SOURCE.len())?;
        if source != SOURCE.as_bytes() {
            return Err(format!(
                "settled by another build of the solver (source {}, this build {SOURCE})",
                String::from_utf8_lossy(source)
            ));
        }
        let toml_len = r.u64()? as usize;
        let toml = std::str::from_utf8(r.take(toml_len)?)
            .map_err(|_| "the scene text is not UTF-8")?
            .to_string();
        let duration = f64::from_le_bytes(r.take(8)?.try_into().unwrap());
        let n = r.u64()? as usize;
        let mut arrays = Vec::with_capacity(7);
        for _ in 0..7 {
            let raw = r.take(n.checked_mul(8).ok_or("particle count too large")?)?;
            arrays.push(
                raw.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                    .collect::<Vec<f64>>(),
            );
        }
        if r.pos != body.len() {
            return Err(format!("{} bytes after the data", body.len() - r.pos));
        }
        let mut a = arrays.into_iter();
        let mut next = || a.next().unwrap();
        let fluid = FluidState {
            x: next(),
            z: next(),
            u: vec![0.0; n],
            w: vec![0.0; n],
            pressure: next(),
            predicted_x: next(),
            predicted_z: next(),
        };
        let (candidate_x, candidate_z) = (next(), next());
        Ok((
            toml,
            duration,
            Settled {
                fluid,
                candidate_x,
                candidate_z,
            },
        ))
    }
}

/// Reads a stored start's fields in turn.
struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.b.len());
        let end = end.ok_or_else(|| format!("truncated at byte {}", self.pos))?;
        let out = &self.b[self.pos..end];
        self.pos = end;
        Ok(out)
    }

    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
}

/// What [`load`] did.
#[derive(Clone, Debug, PartialEq)]
pub enum Loaded {
    /// The scene starts from the lattice or is not valid: nothing to load.
    NotSettled,
    /// The process's cache already holds the scene's settled liquid.
    Cached,
    /// The directory has no stored start of the scene: its first solver settles it.
    Absent,
    /// The stored start at this path is now in the cache.
    From(PathBuf),
}

/// Put the stored start of `scene` from `dir` (a file named by the scene's key) into the
/// process's cache, so that the next [`crate::Solver::new`] of the scene starts from it with no
/// settling run. An error names the file and why it was not taken (damaged, another build's
/// format, another scene's liquid, particles that are not finite or outside the domain); the
/// scene then settles as without the file.
pub fn load(scene: &Scene, dir: &Path) -> Result<Loaded, String> {
    let Some((k, bare, duration)) = settling(scene) else {
        return Ok(Loaded::NotSettled);
    };
    if lookup(k).is_some() {
        return Ok(Loaded::Cached);
    }
    let path = dir.join(file_name(k));
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Loaded::Absent),
        Err(e) => return Err(format!("stored start {}: {e}", path.display())),
    };
    let fail = |why: String| format!("stored start {}: {why}", path.display());
    let (toml, d, st) = StoredStart::decode(&bytes).map_err(fail)?;
    if toml != bare.to_toml() || d.to_bits() != duration.to_bits() {
        return Err(fail("it was settled for another scene".into()));
    }
    let n = crate::lattice::Dims::of(&bare).n_fluid();
    if st.fluid.len() as f64 != n {
        return Err(fail(format!(
            "{} particles where the scene has {n}",
            st.fluid.len()
        )));
    }
    let dom = bare.domain();
    let inside = |x: &[f64], z: &[f64]| {
        x.iter()
            .zip(z)
            .all(|(&x, &z)| x >= dom.x0 && x <= dom.x1 && z >= dom.z0 && z <= dom.z1)
    };
    let f = &st.fluid;
    if !(inside(&f.x, &f.z)
        && inside(&f.predicted_x, &f.predicted_z)
        && inside(&st.candidate_x, &st.candidate_z)
        && f.pressure.iter().all(|p| p.is_finite()))
    {
        return Err(fail(
            "a particle outside the domain or a pressure that is not finite".into(),
        ));
    }
    remember(k, st);
    Ok(Loaded::From(path))
}

/// Environment variable naming the start cache, a directory of settled starts
/// (docs/fmu.md#the-start-cache): an FMU instance or a `tld` command whose scene settles keeps
/// its settled liquid there ([`keep`]), a later process of the same build starts from it
/// ([`load`]).
pub const CACHE_ENV: &str = "TLD_START_CACHE";

/// The start cache directory, if [`CACHE_ENV`] names one.
pub fn cache_dir() -> Option<PathBuf> {
    std::env::var_os(CACHE_ENV)
        .filter(|v| !v.is_empty())
        .map(Into::into)
}

/// Keep the settled start of `scene` in `dir` as its [`StoredStart`] file (from the process's
/// cache, or settled now; [`StoredStart::write_to`]). The path written, None when the scene does
/// not settle; an error names the directory and the reason.
pub fn keep(scene: &Scene, dir: &Path) -> Result<Option<PathBuf>, String> {
    let Some(st) = crate::Solver::stored_start(scene).map_err(|e| e.to_string())? else {
        return Ok(None);
    };
    st.write_to(dir).map(Some)
}

/// A directory of stored starts to look in before a scene settles, with the words that name it
/// in the log lines of [`with_start`].
#[derive(Clone, Debug)]
pub struct Place {
    /// The directory.
    pub dir: PathBuf,
    /// What a file taken from it is, after "equilibrium start from" (e.g. "the stored start").
    pub file: &'static str,
    /// The directory, after "no stored start of this scene in" (e.g. "the resources").
    pub name: &'static str,
}

/// A log line of [`with_start`].
#[derive(Clone, Debug, PartialEq)]
pub enum Note {
    /// What the start did: a file taken, a start kept, a scene that settles.
    Event(String),
    /// A file that could not be taken (the scene then settles) or a start that could not be kept.
    Warning(String),
}

/// Build the solver of `scene` with `build` (which calls [`crate::Solver::new`] on this scene),
/// its equilibrium start taken from `stored` (e.g. the FMU's resources) or else from the start
/// cache ([`cache_dir`]), whichever holds it first ([`load`]). When neither does and the scene
/// settles, the settled start is then kept in the start cache, if there is one ([`keep`]).
/// `note` receives a line for the file taken, for the places searched in vain and the start
/// kept, and a warning for a file refused (the next place is searched, else the scene settles
/// as without it) or a start that could not be written.
pub fn with_start<T, E>(
    scene: &Scene,
    stored: Option<Place>,
    note: &mut dyn FnMut(Note),
    build: impl FnOnce() -> Result<T, E>,
) -> Result<T, E> {
    let cache = cache_dir();
    let cached = cache.clone().map(|dir| Place {
        dir,
        file: "the start cache",
        name: "the start cache",
    });
    let mut searched = Vec::new();
    // the first place that has the scene's liquid (or a scene that does not settle) ends the search
    let settles = stored
        .iter()
        .chain(&cached)
        .all(|p| match load(scene, &p.dir) {
            Ok(Loaded::From(path)) => {
                note(Note::Event(format!(
                    "equilibrium start from {} {}",
                    p.file,
                    path.display()
                )));
                false
            }
            Ok(Loaded::Cached | Loaded::NotSettled) => false,
            Ok(Loaded::Absent) => {
                searched.push(p.name);
                true
            }
            Err(e) => {
                note(Note::Warning(format!(
                    "{e}; the equilibrium start settles the scene"
                )));
                searched.push(p.name);
                true
            }
        });
    if settles && !searched.is_empty() {
        note(Note::Event(format!(
            "no stored start of this scene in {}: the equilibrium start settles it",
            searched.join(" or ")
        )));
    }
    let solver = build()?;
    if let (true, Some(dir)) = (settles, cache) {
        match keep(scene, &dir) {
            Ok(Some(path)) => note(Note::Event(format!(
                "kept the settled start in the start cache {}",
                path.display()
            ))),
            Ok(None) => {}
            Err(e) => note(Note::Warning(format!(
                "cannot keep the settled start ({CACHE_ENV}): {e}"
            ))),
        }
    }
    Ok(solver)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BaseAccel, Solver};

    /// A small tank settled briefly: cheap, and a key no other test uses (each test its own
    /// length, since the cache is shared by the process's tests).
    fn scene(length: f64) -> Scene {
        let mut s = Scene::default();
        s.tank.length = length;
        s.tank.depth = 0.06;
        s.tank.height = 0.2;
        s.numerics.dp = 0.01;
        s.numerics.dt = 1.0e-3;
        s.screens.clear();
        s.initial.settle = Some(0.3);
        s
    }

    /// Forget key `k` (as if a new process).
    fn forget(k: u64) {
        CACHE.lock().unwrap().retain(|(c, _)| *c != k);
    }

    fn key_of_scene(s: &Scene) -> u64 {
        settling(s).unwrap().0
    }

    /// The state after a few steps of sway from the start of `s`.
    fn stepped(s: &Scene) -> crate::SolverState {
        let mut solver = Solver::new(s).unwrap();
        for _ in 0..20 {
            solver.step(1.0e-3, BaseAccel { ax: 0.5, az: 0.0 }).unwrap();
        }
        solver.state()
    }

    #[test]
    fn a_stored_start_gives_the_bits_of_the_settling_run() {
        let s = scene(0.31);
        let dir = tempfile::tempdir().unwrap();
        let stored = Solver::stored_start(&s).unwrap().unwrap();
        assert_eq!(Some(stored.name.clone()), stored_name(&s));
        let settled_run = stepped(&s);
        std::fs::write(dir.path().join(&stored.name), &stored.bytes).unwrap();
        forget(key_of_scene(&s));
        let loaded = load(&s, dir.path()).unwrap();
        assert_eq!(loaded, Loaded::From(dir.path().join(&stored.name)));
        assert_eq!(load(&s, dir.path()).unwrap(), Loaded::Cached);
        assert_eq!(stepped(&s), settled_run, "the same bits from the file");
        // written again from the loaded liquid: the same bytes
        assert_eq!(Solver::stored_start(&s).unwrap().unwrap(), stored);
    }

    #[test]
    fn the_stored_name_follows_the_liquid_not_the_preset_or_the_screens() {
        let mut a = Scene::t3_with_screens();
        a.numerics.preset = Some("standard".into());
        let mut b = Scene::t3_with_screens();
        b.screens.clear();
        b.probes.x = vec![0.3];
        assert_eq!(stored_name(&a), stored_name(&b));
        b.tank.depth += 1e-3;
        assert_ne!(stored_name(&a), stored_name(&b));
        a.numerics.preset = Some("draft".into());
        assert_ne!(stored_name(&a), stored_name(&Scene::t3_with_screens()));
        a.initial.settle = Some(0.0);
        assert_eq!(stored_name(&a), None, "a lattice start stores nothing");
    }

    #[test]
    fn damaged_or_foreign_stored_starts_are_refused_naming_the_file() {
        let s = scene(0.33);
        let other = scene(0.35);
        let stored = Solver::stored_start(&s).unwrap().unwrap();
        let foreign = Solver::stored_start(&other).unwrap().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(&stored.name);
        let k = key_of_scene(&s);
        let refused = |bytes: &[u8], why: &str| {
            std::fs::write(&path, bytes).unwrap();
            forget(k);
            let e = load(&s, dir.path()).unwrap_err();
            assert!(e.contains(&stored.name) && e.contains(why), "{e}");
            assert!(lookup(k).is_none(), "nothing cached from a refused file");
        };
        let mut flipped = stored.bytes.clone();
        let mid = flipped.len() / 2;
        flipped[mid] ^= 0x10;
        refused(&flipped, "checksum mismatch");
        refused(&stored.bytes[..stored.bytes.len() - 9], "checksum mismatch");
        refused(&stored.bytes[..10], "no TLDSTART header");
        let mut version = stored.bytes.clone();
        version[8] = 9;
        refused(&version, "format version 9");
        let mut source = stored.bytes.clone();
        source[12] ^= 0x01;
        let n = source.len() - 8;
        let sum = checksum(&source[..n]);
        source[n..].copy_from_slice(&sum.to_le_bytes());
        refused(&source, "another build of the solver");
        refused(&foreign.bytes, "another scene");
        forget(k);
        assert_eq!(
            load(&s, tempfile::tempdir().unwrap().path()).unwrap(),
            Loaded::Absent
        );
        let mut lattice = s.clone();
        lattice.initial.settle = Some(0.0);
        assert_eq!(load(&lattice, dir.path()).unwrap(), Loaded::NotSettled);
        // a refused file leaves the scene to settle as without it
        assert!(Solver::new(&s).is_ok());
    }

    /// A file whose checksum is right but whose particles are not (as a hand-made file could
    /// be) is refused too.
    #[test]
    fn a_sealed_stored_start_with_bad_particles_is_refused() {
        let s = scene(0.37);
        let stored = Solver::stored_start(&s).unwrap().unwrap();
        let (toml, d, mut st) = StoredStart::decode(&stored.bytes).unwrap();
        let (_, bare) = key(&s.resolved().unwrap(), d);
        assert_eq!(toml, bare.to_toml());
        let dir = tempfile::tempdir().unwrap();
        let k = key_of_scene(&s);
        st.fluid.z[3] = f64::NAN;
        let bad = StoredStart::new(&bare, d, &st);
        std::fs::write(dir.path().join(&bad.name), &bad.bytes).unwrap();
        forget(k);
        let e = load(&s, dir.path()).unwrap_err();
        assert!(e.contains("outside the domain"), "{e}");
        st.fluid.z[3] = 0.01;
        let f = &mut st.fluid;
        for a in [&mut f.x, &mut f.z, &mut f.u, &mut f.w, &mut f.pressure] {
            a.pop();
        }
        for a in [&mut f.predicted_x, &mut f.predicted_z] {
            a.pop();
        }
        st.candidate_x.pop();
        st.candidate_z.pop();
        let short = StoredStart::new(&bare, d, &st);
        assert!(StoredStart::decode(&short.bytes).is_ok());
        std::fs::write(dir.path().join(&short.name), &short.bytes).unwrap();
        let e = load(&s, dir.path()).unwrap_err();
        assert!(e.contains("particles where the scene has"), "{e}");
    }
}
