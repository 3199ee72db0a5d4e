//! The files of `TunedLiquidDamper.fmu` besides the library: `modelDescription.xml` (generated from
//! the FMU's variable table, dated at packaging), `resources/default_scene.toml`,
//! `documentation/index.html` and the stored starts ([`crate::starts`]); the zip that holds them;
//! the checked-in copies under `modelDescription/`.

use crate::date::UtcDateTime;
use crate::paths::workspace_root;
use std::io::Write;
use std::path::{Path, PathBuf};
use tld_solver::{Scene, StoredStart};
use TunedLiquidDamper::model_description::{
    guid, model_description_xml, model_description_xml_generated_at,
};
use TunedLiquidDamper::tld_model::STORED_STARTS_DIR;
use TunedLiquidDamper::vars::{Causality, Kind, Start, LOG_CATEGORIES, VARIABLES};
use TunedLiquidDamper::MODEL_IDENTIFIER;

/// Name of the default scene file in `resources/`.
pub const DEFAULT_SCENE_FILE: &str = "default_scene.toml";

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
<li>The liquid advances on its own grid of internal SPH steps <code>dt</code>, whatever the communication steps: a doStep completes
every internal step whose end it reaches, each driven by the time average of the held inputs over it; outputs are those of the last
completed internal step (at most <code>dt</code> old; unchanged by a doStep that completes none), so no output depends directly on an input.
Variable communication step sizes are allowed; each <code>fmi2DoStep</code> must start at the time the previous one ended and may take at most
1e9 fluid-particle internal steps (the bound is logged at initialisation).</li>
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

/// Write `<out_dir>/TunedLiquidDamper.fmu` around an already built `libTunedLiquidDamper.so` and
/// the stored starts `starts` (in `resources/start/`), with `generated` as the modelDescription's
/// `generationDateAndTime` and the entries' zip time stamps.
pub fn write_fmu(
    lib: &Path,
    starts: &[StoredStart],
    out_dir: &Path,
    generated: UtcDateTime,
) -> Result<PathBuf, String> {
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
    let mut opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    // Zip time stamps are local-time fields from 1980 on: the UTC packaging time where it fits.
    if let Ok(t) = zip::DateTime::from_date_and_time(
        u16::try_from(generated.year).unwrap_or(0),
        generated.month as u8,
        generated.day as u8,
        generated.hour as u8,
        generated.minute as u8,
        generated.second as u8,
    ) {
        opts = opts.last_modified_time(t);
    }
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            model_description_xml_generated_at(&generated.xs_date_time()).into_bytes(),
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
    entries.extend(starts.iter().map(|s| {
        (
            format!("resources/{STORED_STARTS_DIR}/{}", s.name),
            s.bytes.clone(),
        )
    }));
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
/// `modelDescription.xml` (the packaged one without its `generationDateAndTime`) and
/// `resources/default_scene.toml`.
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn entries(fmu: &Path) -> Vec<(String, Vec<u8>)> {
        let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
        (0..z.len())
            .map(|i| {
                let mut e = z.by_index(i).unwrap();
                let mut b = Vec::new();
                e.read_to_end(&mut b).unwrap();
                (e.name().to_string(), b)
            })
            .collect()
    }

    /// Same library and packaging time → the same bytes; the entries are the FMI layout and the
    /// modelDescription carries the packaging time.
    #[test]
    fn packaging_is_deterministic_for_a_given_time() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let lib = dir.join("lib.so");
        std::fs::write(&lib, b"not really a library").unwrap();
        let at = crate::date::UtcDateTime::from_unix(1_700_000_000);
        let a = write_fmu(&lib, &[], &dir.join("a"), at).unwrap();
        let b = write_fmu(&lib, &[], &dir.join("b"), at).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        let e = entries(&a);
        let names: Vec<&str> = e.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "modelDescription.xml",
                "binaries/linux64/TunedLiquidDamper.so",
                "resources/default_scene.toml",
                "documentation/index.html"
            ]
        );
        let xml = String::from_utf8(e[0].1.clone()).unwrap();
        assert!(xml.contains(r#"generationDateAndTime="2023-11-14T22:13:20Z""#));
        assert_eq!(e[1].1, b"not really a library");
        let later = write_fmu(
            &lib,
            &[],
            &dir.join("c"),
            crate::date::UtcDateTime::from_unix(1_800_000_000),
        )
        .unwrap();
        assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&later).unwrap());
    }
}
