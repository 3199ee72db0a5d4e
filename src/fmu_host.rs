//! A small FMI 2.0 Co-Simulation importer for `TunedLiquidDamper.fmu` (docs/fmu.md), used by the
//! CLI (`tld demo`, `tld cosim`), the root examples and the co-simulation tests.
//!
//! [`FmuTld::load`] unzips the `.fmu` (with the `zip` crate) into a fresh directory under
//! `target/fmu_host/`, loads `binaries/linux64/TunedLiquidDamper.so` with `libloading`, reads the
//! value references and base types of the variables from `modelDescription.xml`, instantiates with a
//! logger callback, sets the parameters by value reference, runs `fmi2SetupExperiment`,
//! `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, and then serves as a
//! [`tld_cosim::TldModel`]: `step(dt, ax, az)` = `fmi2SetReal(ax, az)` + `fmi2DoStep(t, dt)` +
//! `fmi2GetReal(Fx, Fz, eta_left, eta_center, eta_right)`. The initial output is the FMU's outputs at
//! t = 0 (liquid at rest: `Fx = 0`, `Fz = -rho g h L b`).
//!
//! Every failure is an `Err(String)` naming the FMI function and its status, followed by the log
//! lines the FMU sent since the previous call (the FMU logs the variable and the reason,
//! docs/fmu.md). A communication step is one `fmi2DoStep`: the FMU halves its internal SPH step
//! itself when a splash breaks the time-step limit (`Solver::advance`), so the host never rolls
//! back.

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use tld_cosim::{TldModel, TldOutput};
use TunedLiquidDamper::ffi::*;

/// A parameter value for [`FmuTld::load`] (the FMU's parameters are Real, Boolean or String).
#[derive(Debug, Clone, PartialEq)]
pub enum Param {
    /// `fmi2SetReal`.
    Real(f64),
    /// `fmi2SetBoolean`.
    Bool(bool),
    /// `fmi2SetString`.
    Str(String),
}

/// One scalar variable of `modelDescription.xml`: name, value reference, base type (`Real`,
/// `Boolean`, `String`, `Integer`) and causality.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelVariable {
    /// Variable name.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Base type element name (`Real`, `Boolean`, `String`, `Integer`).
    pub kind: String,
    /// Causality attribute (`input`, `output`, `parameter`, …).
    pub causality: String,
}

/// The parts of `modelDescription.xml` this importer needs.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    /// `guid` attribute (passed to fmi2Instantiate).
    pub guid: String,
    /// `modelIdentifier` of the CoSimulation element (the library name).
    pub model_identifier: String,
    /// Scalar variables in document order.
    pub variables: Vec<ModelVariable>,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let pat = format!(" {name}=\"");
    let i = tag.find(&pat)? + pat.len();
    let j = tag[i..].find('"')? + i;
    Some(
        tag[i..j]
            .replace("&quot;", "\"")
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&"),
    )
}

impl ModelDescription {
    /// Parse the attributes this importer needs from the XML text (a plain scanner: the file is
    /// generated from the FMU's variable table and has one `ScalarVariable` element per variable).
    pub fn parse(xml: &str) -> Result<Self, String> {
        let root_start = xml
            .find("<fmiModelDescription")
            .ok_or("modelDescription.xml: no <fmiModelDescription> element")?;
        let root_tag = &xml[root_start..root_start + xml[root_start..].find('>').unwrap_or(0)];
        let guid = attr(root_tag, "guid").ok_or("modelDescription.xml: no guid attribute")?;
        let model_identifier = xml
            .find("<CoSimulation")
            .and_then(|i| {
                attr(
                    &xml[i..i + xml[i..].find('>').unwrap_or(0)],
                    "modelIdentifier",
                )
            })
            .ok_or("modelDescription.xml: no <CoSimulation modelIdentifier=...>")?;
        let mut variables = Vec::new();
        let mut rest = xml;
        while let Some(i) = rest.find("<ScalarVariable") {
            rest = &rest[i..];
            let end = rest
                .find('>')
                .ok_or("modelDescription.xml: unterminated ScalarVariable")?;
            let tag = &rest[..end];
            let name =
                attr(tag, "name").ok_or("modelDescription.xml: ScalarVariable without name")?;
            let vr = attr(tag, "valueReference")
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| {
                    format!("modelDescription.xml: variable {name} has no valueReference")
                })?;
            let causality = attr(tag, "causality").unwrap_or_else(|| "local".into());
            // The type element follows the start tag (unless the element is self-closing).
            let body = &rest[end + 1..];
            let kind = ["Real", "Integer", "Boolean", "String", "Enumeration"]
                .iter()
                .filter_map(|k| body.find(&format!("<{k}")).map(|p| (p, *k)))
                .min()
                .map(|(_, k)| k.to_string())
                .unwrap_or_default();
            variables.push(ModelVariable {
                name,
                vr,
                kind,
                causality,
            });
            rest = &rest[end..];
        }
        Ok(Self {
            guid,
            model_identifier,
            variables,
        })
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ModelVariable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

type InstantiateFn = unsafe extern "C" fn(
    Fmi2String,
    Fmi2Type,
    Fmi2String,
    Fmi2String,
    *const Fmi2CallbackFunctions,
    Fmi2Boolean,
    Fmi2Boolean,
) -> Fmi2Component;
type SetupExperimentFn = unsafe extern "C" fn(
    Fmi2Component,
    Fmi2Boolean,
    Fmi2Real,
    Fmi2Real,
    Fmi2Boolean,
    Fmi2Real,
) -> Fmi2Status;
type ComponentFn = unsafe extern "C" fn(Fmi2Component) -> Fmi2Status;
type FreeFn = unsafe extern "C" fn(Fmi2Component);
type DoStepFn = unsafe extern "C" fn(Fmi2Component, Fmi2Real, Fmi2Real, Fmi2Boolean) -> Fmi2Status;
type GetRealFn = unsafe extern "C" fn(
    Fmi2Component,
    *const Fmi2ValueReference,
    usize,
    *mut Fmi2Real,
) -> Fmi2Status;
/// `fmi2SetReal`, `fmi2SetBoolean`, `fmi2SetString` with values of type `T`.
type SetFn<T> =
    unsafe extern "C" fn(Fmi2Component, *const Fmi2ValueReference, usize, *const T) -> Fmi2Status;

struct Api {
    instantiate: InstantiateFn,
    setup_experiment: SetupExperimentFn,
    enter_init: ComponentFn,
    exit_init: ComponentFn,
    terminate: ComponentFn,
    free_instance: FreeFn,
    do_step: DoStepFn,
    get_real: GetRealFn,
    set_real: SetFn<Fmi2Real>,
    set_boolean: SetFn<Fmi2Boolean>,
    set_string: SetFn<Fmi2String>,
}

/// Log lines received from the FMU (the logger's component environment points at one of these).
type LogSink = Mutex<Vec<String>>;

/// The host's logger. `fmi2CallbackLogger` is variadic; Rust cannot define a variadic function on
/// stable, so this is a six-argument function cast to the variadic pointer type. That is sound for
/// this FMU, which always calls the logger with the format `"%s"` and the message as the single extra
/// argument (fmu/src/shell/logging.rs), on the x86-64/AArch64 Linux calling conventions (`binaries/linux64`),
/// where a pointer passed as the first variadic argument arrives in the same register as a sixth
/// fixed argument. The format is checked: anything but `"%s"` is logged verbatim.
unsafe extern "C" fn logger(
    env: Fmi2ComponentEnvironment,
    instance: Fmi2String,
    status: Fmi2Status,
    category: Fmi2String,
    format: Fmi2String,
    arg: *const c_char,
) {
    // SAFETY: the FMU passes NUL-terminated strings (or NULL) valid for the call.
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let fmt = s(format);
    let msg = if fmt == "%s" { s(arg) } else { fmt };
    let status = match status {
        FMI2_OK => "ok",
        FMI2_WARNING => "warning",
        FMI2_DISCARD => "discard",
        FMI2_ERROR => "error",
        FMI2_FATAL => "fatal",
        _ => "pending",
    };
    let line = format!("[{} {status} {}] {msg}", s(instance), s(category));
    if env.is_null() {
        eprintln!("{line}");
        return;
    }
    // SAFETY: env is the `LogSink` boxed by `FmuTld::load`, alive until fmi2FreeInstance returned.
    let sink = unsafe { &*(env as *const LogSink) };
    if let Ok(mut v) = sink.lock() {
        v.push(line);
    }
}

/// A loaded, initialised instance of `TunedLiquidDamper.fmu` acting as a [`TldModel`]
/// (docs/fmu.md).
pub struct FmuTld {
    api: Api,
    comp: Fmi2Component,
    log: Box<LogSink>,
    md: ModelDescription,
    t: f64,
    vr_in: [u32; 2],
    vr_out: [u32; 5],
    vr_fluid: Option<u32>,
    dir: PathBuf,
    terminated: bool,
    // Declared last: dropped after the instance is freed.
    _lib: libloading::Library,
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Unzip `fmu` into `dir`.
fn unzip(fmu: &Path, dir: &Path) -> Result<(), String> {
    let f = std::fs::File::open(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut z = zip::ZipArchive::new(f)
        .map_err(|e| format!("{}: not a zip archive: {e}", fmu.display()))?;
    z.extract(dir)
        .map_err(|e| format!("unzip {} into {}: {e}", fmu.display(), dir.display()))
}

impl FmuTld {
    /// Unzip, load, instantiate (`instance` name), set `params` (by name, looked up in
    /// `modelDescription.xml`), set up the experiment at t = 0 and initialise. `logging_on` turns the
    /// FMU's debug logging on (errors are always logged and reported in the `Err`).
    pub fn load(
        fmu: &Path,
        instance: &str,
        params: &[(&str, Param)],
        logging_on: bool,
    ) -> Result<Self, String> {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = tld_package::target_dir()
            .join("fmu_host")
            .join(format!("{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let r = Self::load_in(fmu, &dir, instance, params, logging_on);
        if r.is_err() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        r
    }

    fn load_in(
        fmu: &Path,
        dir: &Path,
        instance: &str,
        params: &[(&str, Param)],
        logging_on: bool,
    ) -> Result<Self, String> {
        unzip(fmu, dir)?;
        let md_path = dir.join("modelDescription.xml");
        let xml =
            std::fs::read_to_string(&md_path).map_err(|e| format!("{}: {e}", md_path.display()))?;
        let md = ModelDescription::parse(&xml)?;
        let so = dir
            .join("binaries/linux64")
            .join(format!("{}.so", md.model_identifier));
        // SAFETY: loading the FMU's library runs its initialisers; it is the FMU we are asked to host.
        let lib = unsafe { libloading::Library::new(&so) }
            .map_err(|e| format!("load {}: {e}", so.display()))?;
        macro_rules! sym {
            ($name:literal, $ty:ty) => {{
                // SAFETY: the symbol has the FMI 2.0 signature `$ty` (checked against fmi-sys in tests/fmu_abi.rs).
                let s: libloading::Symbol<$ty> = unsafe { lib.get(concat!($name, "\0").as_bytes()) }
                    .map_err(|e| format!("{}: missing {}: {e}", so.display(), $name))?;
                *s
            }};
        }
        let api = Api {
            instantiate: sym!("fmi2Instantiate", InstantiateFn),
            setup_experiment: sym!("fmi2SetupExperiment", SetupExperimentFn),
            enter_init: sym!("fmi2EnterInitializationMode", ComponentFn),
            exit_init: sym!("fmi2ExitInitializationMode", ComponentFn),
            terminate: sym!("fmi2Terminate", ComponentFn),
            free_instance: sym!("fmi2FreeInstance", FreeFn),
            do_step: sym!("fmi2DoStep", DoStepFn),
            get_real: sym!("fmi2GetReal", GetRealFn),
            set_real: sym!("fmi2SetReal", SetFn<Fmi2Real>),
            set_boolean: sym!("fmi2SetBoolean", SetFn<Fmi2Boolean>),
            set_string: sym!("fmi2SetString", SetFn<Fmi2String>),
        };
        let vr = |name: &str| {
            md.variable(name)
                .map(|v| v.vr)
                .ok_or_else(|| format!("modelDescription.xml: no variable {name}"))
        };
        let vr_in = [vr("ax")?, vr("az")?];
        let vr_out = [
            vr("Fx")?,
            vr("Fz")?,
            vr("eta_left")?,
            vr("eta_center")?,
            vr("eta_right")?,
        ];
        let vr_fluid = md.variable("fluid_inside").map(|v| v.vr);
        let log: Box<LogSink> = Box::new(Mutex::new(Vec::new()));
        // SAFETY: the six-argument logger stands in for the variadic type (see `logger`).
        let logger_ptr: Fmi2CallbackLogger = Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    Fmi2ComponentEnvironment,
                    Fmi2String,
                    Fmi2Status,
                    Fmi2String,
                    Fmi2String,
                    *const c_char,
                ),
                unsafe extern "C" fn(
                    Fmi2ComponentEnvironment,
                    Fmi2String,
                    Fmi2Status,
                    Fmi2String,
                    Fmi2String,
                    ...
                ),
            >(logger)
        });
        let callbacks = Fmi2CallbackFunctions {
            logger: logger_ptr,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*log as *const LogSink as *mut c_void,
        };
        let resources = format!(
            "file://{}",
            dir.canonicalize()
                .map_err(|e| e.to_string())?
                .join("resources")
                .display()
        );
        let c = |s: &str| CString::new(s).map_err(|_| format!("string with NUL: {s:?}"));
        let (c_name, c_guid, c_res) = (c(instance)?, c(&md.guid)?, c(&resources)?);
        // SAFETY: valid NUL-terminated strings; callbacks outlive the call (the FMU copies them).
        let comp = unsafe {
            (api.instantiate)(
                c_name.as_ptr(),
                FMI2_CO_SIMULATION,
                c_guid.as_ptr(),
                c_res.as_ptr(),
                &callbacks,
                FMI2_FALSE,
                logging_on as Fmi2Boolean,
            )
        };
        if comp.is_null() {
            let lines = log.lock().map(|v| v.join("\n")).unwrap_or_default();
            return Err(format!("fmi2Instantiate returned NULL\n{lines}"));
        }
        let mut me = Self {
            api,
            comp,
            log,
            md,
            t: 0.0,
            vr_in,
            vr_out,
            vr_fluid,
            dir: dir.to_path_buf(),
            terminated: true, // nothing to terminate before initialisation
            _lib: lib,
        };
        for (name, value) in params {
            me.set_parameter(name, value)?;
        }
        // SAFETY: valid component.
        let s =
            unsafe { (me.api.setup_experiment)(me.comp, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0) };
        me.check("fmi2SetupExperiment", s)?;
        // SAFETY: valid component.
        let s = unsafe { (me.api.enter_init)(me.comp) };
        me.check("fmi2EnterInitializationMode", s)?;
        // SAFETY: valid component.
        let s = unsafe { (me.api.exit_init)(me.comp) };
        me.check("fmi2ExitInitializationMode", s)?;
        me.terminated = false;
        Ok(me)
    }

    /// Take the FMU's log lines received so far.
    pub fn take_log(&self) -> Vec<String> {
        self.log
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    fn check(&self, func: &str, s: Fmi2Status) -> Result<(), String> {
        if s == FMI2_OK || s == FMI2_WARNING {
            return Ok(());
        }
        let lines = self.take_log();
        let mut msg = format!("{func} returned {}", status_name(s));
        for l in lines {
            msg.push('\n');
            msg.push_str(&l);
        }
        Err(msg)
    }

    /// Set a parameter by name (only before initialisation, i.e. inside [`FmuTld::load`]).
    fn set_parameter(&mut self, name: &str, value: &Param) -> Result<(), String> {
        let v = self
            .md
            .variable(name)
            .ok_or_else(|| format!("the FMU has no variable {name:?}"))?
            .clone();
        let vr = [v.vr];
        // SAFETY: valid component, one value reference and one value.
        let s = unsafe {
            match (v.kind.as_str(), value) {
                ("Real", Param::Real(x)) => (self.api.set_real)(self.comp, vr.as_ptr(), 1, x),
                ("Boolean", Param::Bool(b)) => {
                    let b = *b as Fmi2Boolean;
                    (self.api.set_boolean)(self.comp, vr.as_ptr(), 1, &b)
                }
                ("String", Param::Str(x)) => {
                    let cs =
                        CString::new(x.as_str()).map_err(|_| format!("{name}: string with NUL"))?;
                    let p = cs.as_ptr();
                    (self.api.set_string)(self.comp, vr.as_ptr(), 1, &p)
                }
                (k, p) => return Err(format!("parameter {name} is {k}, got {p:?}")),
            }
        };
        self.check(&format!("setting {name}"), s)
    }

    /// Read Real variables by value reference.
    pub fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>, String> {
        let mut out = vec![0.0; vrs.len()];
        // SAFETY: buffers of matching length.
        let s =
            unsafe { (self.api.get_real)(self.comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetReal", s)?;
        Ok(out)
    }

    /// Containment health `fluid_inside` (fraction of particles inside the tank, docs/fmu.md).
    pub fn fluid_inside(&self) -> Result<f64, String> {
        match self.vr_fluid {
            Some(vr) => Ok(self.get_real(&[vr])?[0]),
            None => Ok(f64::NAN),
        }
    }

    /// Current communication time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    fn outputs(&self) -> Result<TldOutput, String> {
        let v = self.get_real(&self.vr_out)?;
        Ok(TldOutput {
            fx: v[0],
            fz: v[1],
            eta: [v[2], v[3], v[4]],
        })
    }
}

impl TldModel for FmuTld {
    /// `fmi2SetReal(ax, az)`, `fmi2DoStep(t, dt)`, `fmi2GetReal(Fx, Fz, eta_*)` (docs/fmu.md).
    fn step(&mut self, dt: f64, ax: f64, az: f64) -> Result<TldOutput, String> {
        let u = [ax, az];
        // SAFETY: two value references, two values.
        let s = unsafe { (self.api.set_real)(self.comp, self.vr_in.as_ptr(), 2, u.as_ptr()) };
        self.check("fmi2SetReal(ax, az)", s)?;
        // SAFETY: valid component.
        let s = unsafe { (self.api.do_step)(self.comp, self.t, dt, FMI2_TRUE) };
        self.check(&format!("fmi2DoStep(t = {}, h = {dt})", self.t), s)?;
        // Same accumulation as the Python FmuTld (t += dt) so both masters pass identical times.
        self.t += dt;
        self.outputs()
    }

    fn initial_output(&mut self) -> Result<TldOutput, String> {
        self.outputs()
    }
}

impl Drop for FmuTld {
    fn drop(&mut self) {
        // SAFETY: valid component; freed exactly once; the logger's sink outlives the call.
        unsafe {
            if !self.terminated {
                (self.api.terminate)(self.comp);
            }
            (self.api.free_instance)(self.comp);
        }
        // The library is linked with -z nodelete, so its file may go while it stays mapped.
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The packaged FMU `target/fmu/TunedLiquidDamper.fmu`, built ([`tld_package::package_fmu`])
/// when `rebuild` or when it is missing.
pub fn ensure_fmu(rebuild: bool) -> Result<PathBuf, String> {
    let out = tld_package::default_out_dir();
    let path = out.join("TunedLiquidDamper.fmu");
    if rebuild || !path.is_file() {
        return tld_package::package_fmu(&out);
    }
    Ok(path)
}
