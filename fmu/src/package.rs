//! Packaging of `TunedLiquidDamper.fmu` (DESIGN §2): a zip with
//! `modelDescription.xml`, `binaries/linux64/TunedLiquidDamper.so`, `resources/default_scene.toml`
//! and `documentation/index.html`, all generated from this crate (the variable table).

use crate::model_description::{guid, model_description_xml, MODEL_IDENTIFIER};
use crate::vars::{Causality, Kind, Start, LOG_CATEGORIES, VARIABLES};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use tld_solver::Scene;

/// Name of the default scene file in `resources/`.
pub const DEFAULT_SCENE_FILE: &str = "default_scene.toml";

/// The workspace root (the parent of this crate's manifest directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The cargo target directory: `$CARGO_TARGET_DIR`, else `<workspace>/target`.
pub fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => {
            let d = PathBuf::from(d);
            if d.is_absolute() {
                d
            } else {
                workspace_root().join(d)
            }
        }
        None => workspace_root().join("target"),
    }
}

/// The resource file `resources/default_scene.toml`: the FMU's default scene
/// (`Scene::t3_with_screens()`), a template for the `scene` parameter.
pub fn default_scene_toml() -> String {
    format!(
        "# Default scene of the TunedLiquidDamper FMU: the thesis's T3 tank with screens at 0.4 L and 0.6 L.\n\
         # Copy and edit, then set the FMU parameter scene = \"<file>\" (a name in resources/ or an absolute path).\n\
         # Scalar parameters set by the host (L, b, h, H, ceiling, screens, Cl, Cm, dp, h_dp, dt, rho, nu, g, preset)\n\
         # override this file; [excitation] is ignored by the FMU (its inputs are ax, az).\n\n{}",
        Scene::t3_with_screens().to_toml()
    )
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `documentation/index.html`: variables, conventions, parameter precedence, logging, states.
pub fn documentation_html() -> String {
    let mut rows = String::new();
    for (i, v) in VARIABLES.iter().enumerate() {
        let c = match v.causality {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
        };
        let t = match v.kind {
            Kind::Real => "Real",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        };
        let start = match v.start {
            Start::Real(x) => format!("{x:?}"),
            Start::Boolean(b) => b.to_string(),
            Start::Str(s) => format!("\"{s}\""),
            Start::None => String::new(),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{i}</td><td>{c}</td><td>{t}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.unit.unwrap_or(""),
            html_escape(&start),
            html_escape(v.description)
        ));
    }
    let cats: String = LOG_CATEGORIES
        .iter()
        .map(|(n, d)| format!("<li><code>{n}</code>: {}</li>", html_escape(d)))
        .collect();
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{MODEL_IDENTIFIER} FMU</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}td,th{{border:1px solid #ccc;padding:2px 6px}}table{{border-collapse:collapse}}</style></head>
<body>
<h1>{MODEL_IDENTIFIER} — FMI 2.0 Co-Simulation FMU</h1>
<p>A tuned liquid damper: a 2-D explicit incompressible SPH model of a rectangular tank with damping screens
(thesis chapters 2–6). The host gives the tank's absolute base acceleration <code>ax</code>, <code>az</code>;
the FMU returns the liquid's force on the tank <code>Fx</code>, <code>Fz</code> and the wave heights.
GUID <code>{}</code>, version {}.</p>
<h2>Conventions</h2>
<ul>
<li>x runs from the left wall (x = 0) to the right wall (x = L), z up; SI units.</li>
<li>A rigidly moving liquid gives <code>Fx = -m_w ax</code>; a held <code>ax &gt; 0</code> raises the surface at the left wall.</li>
<li>At t = 0 the liquid is at rest and flat: <code>Fz = -rho g h L b</code>, <code>Fx = 0</code>, etas 0, <code>fluid_inside = 1</code>.</li>
<li>Inputs are held over a communication step, which is split into equal internal SPH steps of at most <code>dt</code>.
Variable communication step sizes are allowed; each <code>fmi2DoStep</code> must start at the time the previous one ended.</li>
<li>The structure equation that uses <code>Fx</code>: <code>Ms Xdd + Cs Xd + Ks X = F_ext + Fx</code>.</li>
</ul>
<h2>Parameters and precedence</h2>
<p>All parameters are fixed: set them before <code>fmi2ExitInitializationMode</code>, where they are validated together; every problem
is logged in one message naming the variable (e.g. <code>h (tank.depth): depth … must be below the lid</code>) and the call returns fmi2Error.</p>
<ol>
<li>Base scene: the <code>scene</code> file if given (a TOML file in the FMU's <code>resources/</code>, e.g. <code>{DEFAULT_SCENE_FILE}</code>,
or an absolute path / file: URI); otherwise the T3 tank with screens at 0.4 L and 0.6 L.</li>
<li>Without a scene file every scalar parameter applies (their start values are the T3 defaults). With a scene file only the
scalars the host set override it: <code>screens</code> replaces the file's screens (each with <code>Cl</code>, <code>Cm</code>); <code>Cl</code>/<code>Cm</code> set by the host apply to every screen.</li>
<li>A non-empty <code>preset</code> (<code>draft</code>, <code>standard</code>, <code>fine</code>: the explicit pressure scheme; <code>accurate</code>: the converged one) overrides <code>dp</code>, <code>dt</code> and the pressure scheme.</li>
</ol>
<p>After initialization, the Real and Boolean parameters read back the effective values.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>
{rows}</table>
<h2>Behaviour</h2>
<ul>
<li>Any number of independent instances; <code>fmi2Reset</code> returns to start values.</li>
<li>FMU states: get/set/free and serialization (versioned bytes carrying the GUID and a size check); a serialized state restores into a fresh
instance with the same parameters.</li>
<li>NaN or infinite inputs, invalid parameters, calls in the wrong state, and failed steps (blow-up, time-step limit) return fmi2Error with a log line.
An internal panic returns fmi2Fatal; it never crosses into the host.</li>
<li>Not provided: directional derivatives, input/output derivatives, asynchronous steps.</li>
</ul>
<h2>Log categories</h2>
<ul>{cats}</ul>
<p>Errors are always passed to the host's logger; other messages when logging is on for their category.</p>
</body></html>
"#,
        guid(),
        env!("CARGO_PKG_VERSION"),
    )
}

/// Build the cdylib with `cargo build --release -p tld-fmu --lib` (cargo from `$CARGO`, else
/// `cargo` on PATH) and return the path of `libTunedLiquidDamper.so` in the target directory.
pub fn build_library() -> Result<PathBuf, String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(&cargo)
        .args(["build", "--release", "-p", "tld-fmu", "--lib"])
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("cannot run {}: {e}", cargo.to_string_lossy()))?;
    if !status.success() {
        return Err(format!(
            "cargo build --release -p tld-fmu failed ({status})"
        ));
    }
    let lib = target_dir()
        .join("release")
        .join(format!("lib{MODEL_IDENTIFIER}.so"));
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(format!("built, but {} is missing", lib.display()))
    }
}

/// Build the shared library and write `<out_dir>/TunedLiquidDamper.fmu` (DESIGN §2; the CLI
/// `tld fmu` calls this with `target/fmu`). Returns the path of the .fmu.
pub fn package_fmu(out_dir: &Path) -> Result<PathBuf, String> {
    let lib = build_library()?;
    package_fmu_with_library(&lib, out_dir)
}

/// Write `<out_dir>/TunedLiquidDamper.fmu` around an already built `libTunedLiquidDamper.so`.
pub fn package_fmu_with_library(lib: &Path, out_dir: &Path) -> Result<PathBuf, String> {
    let so = std::fs::read(lib).map_err(|e| format!("cannot read {}: {e}", lib.display()))?;
    std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{MODEL_IDENTIFIER}.fmu"));
    let tmp = out_dir.join(format!(
        ".{MODEL_IDENTIFIER}.fmu.{}.tmp",
        std::process::id()
    ));
    let file =
        std::fs::File::create(&tmp).map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let entries: [(String, Vec<u8>); 4] = [
        (
            "modelDescription.xml".into(),
            model_description_xml().as_bytes().to_vec(),
        ),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), so),
        (
            format!("resources/{DEFAULT_SCENE_FILE}"),
            default_scene_toml().into_bytes(),
        ),
        (
            "documentation/index.html".into(),
            documentation_html().into_bytes(),
        ),
    ];
    let werr = |e: &dyn std::fmt::Display| format!("writing {}: {e}", tmp.display());
    for (name, data) in &entries {
        zip.start_file(name.as_str(), opts).map_err(|e| werr(&e))?;
        zip.write_all(data).map_err(|e| werr(&e))?;
    }
    zip.finish().map_err(|e| werr(&e))?;
    std::fs::rename(&tmp, &path)
        .map_err(|e| format!("cannot move {} to {}: {e}", tmp.display(), path.display()))?;
    Ok(path)
}

/// The checked-in files under `modelDescription/` and their generated contents:
/// `modelDescription.xml` and `resources/default_scene.toml`.
pub fn checked_in_files() -> Vec<(PathBuf, String)> {
    let dir = workspace_root().join("modelDescription");
    vec![
        (
            dir.join("modelDescription.xml"),
            model_description_xml().to_string(),
        ),
        (
            dir.join("resources").join(DEFAULT_SCENE_FILE),
            default_scene_toml(),
        ),
    ]
}

/// Rewrite the checked-in files under `modelDescription/` from the code.
pub fn write_checked_in_files() -> Result<(), String> {
    for (path, text) in checked_in_files() {
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
        }
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}
