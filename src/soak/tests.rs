//! `tld soak` (D15 containment soak): method settings and a very short run of the real code path
//! (0.5 s, draft, two methods) that checks the files and their columns.

use super::*;
use tld_solver::scene::Containment;

/// Each method sets the D15 fields it names; `muta+reflection` is the product default.
#[test]
fn methods_set_their_containment() {
    let o = options(PathBuf::from("unused"), vec![]);
    for m in Method::ALL {
        let s = o.scene(m);
        let c = &s.containment;
        assert_eq!(Method::from_name(m.name()), Some(m));
        assert_eq!(c.reflection, m.reflects(), "{}", m.name());
        assert_eq!(c.buffer_zone, m == Method::Buffer, "{}", m.name());
        assert_eq!(s.walls.layers, if m == Method::Layers4 { 4 } else { 3 });
        s.validate().unwrap_or_else(|e| panic!("{}: {e}", m.name()));
    }
    assert_eq!(o.scene(Method::Bare).containment.wall_velocity_q, 2.0);
    assert_eq!(o.scene(Method::Muta).containment.wall_velocity_q, 1.0);
    assert_eq!(
        o.scene(Method::MutaReflection).containment,
        Containment::default()
    );
    assert_eq!(
        o.scene(Method::Bare).screens,
        Scene::t3_with_screens().screens
    );
}

fn options(out: PathBuf, methods: Vec<Method>) -> SoakOptions {
    SoakOptions {
        duration: 0.5,
        methods,
        sigma: 300.0,
        seed: 1,
        preset: "draft".into(),
        sample: 0.1,
        skip: None,
        jobs: 1,
        out,
        progress: false,
        command: "tld soak --duration 0.5 --methods bare,muta+reflection --sample 0.1".into(),
        checkpoint: CHECKPOINT_WALL,
    }
}

/// 0.5 s of the soak for `bare` and `muta+reflection` writes `soak.csv` (t and one column per
/// method, 6 rows), `soak.svg` and `summary.md` (one table row per method and the command).
#[test]
fn short_soak_writes_csv_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let o = options(
        dir.path().to_path_buf(),
        vec![Method::Bare, Method::MutaReflection],
    );
    let results = soak(&o).unwrap();
    assert_eq!(results.len(), 2);
    for r in &results {
        assert!(r.failure.is_none(), "{:?}", r.failure);
        assert!((r.t_end - 0.5).abs() < 1e-9);
        assert_eq!(r.samples.len(), 6);
        assert!(r.n_fluid > 1000);
        assert!(r.wall > 0.0);
    }
    let csv = std::fs::read_to_string(dir.path().join("soak.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t [s],fluid_inside bare [1],fluid_inside muta+reflection [1]"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 6);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 3);
        assert!((r[0] - 0.1 * i as f64).abs() < 1e-9, "t = {}", r[0]);
        assert!(r[1..].iter().all(|v| (0.0..=1.0).contains(v)));
    }
    assert_eq!(&rows[0][1..], &[1.0, 1.0]);
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(md.contains(&o.command), "{md}");
    assert!(md.contains("| bare | q_b = 2.0, no reflection"), "{md}");
    assert!(
        md.contains("| muta+reflection | q_b = 1.0, reflection"),
        "{md}"
    );
    assert!(md.contains("σ_F = 300 N, seed 1"), "{md}");
    assert!(!md.contains("Failed runs"), "{md}");
    let svg = std::fs::read_to_string(dir.path().join("soak.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("muta+reflection"));
}

/// `--jobs 2` gives the same numbers as the sequential run (one solver per method, deterministic).
#[test]
fn parallel_methods_match_sequential() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = options(dir.path().to_path_buf(), vec![Method::Muta, Method::Buffer]);
    o.duration = 0.2;
    let a = soak(&o).unwrap();
    o.jobs = 2;
    let b = soak(&o).unwrap();
    for (a, b) in a.iter().zip(&b) {
        assert_eq!(a.method, b.method);
        assert_eq!(a.samples, b.samples);
        assert_eq!(a.x_rms.to_bits(), b.x_rms.to_bits());
    }
}

/// A running method hands out partial results ("running") at every checkpoint; the last result is
/// complete and extends the partial ones.
#[test]
fn checkpoints_report_partial_results() {
    let mut o = options(PathBuf::from("unused"), vec![Method::Reflection]);
    o.duration = 0.3;
    o.checkpoint = 0.0;
    let mut partial = Vec::new();
    let pb = ProgressBar::hidden();
    let r = run_method(&o, Method::Reflection, &pb, &mut |p| {
        partial.push(p.clone())
    })
    .unwrap();
    assert!(r.complete && r.failure.is_none());
    assert_eq!(partial.len(), 2);
    for (k, p) in partial.iter().enumerate() {
        assert!(!p.complete);
        assert_eq!(p.samples.len(), k + 2);
        assert_eq!(p.samples[..], r.samples[..k + 2]);
    }
    assert!(table_md(&partial[..1]).contains("(running)"));
}
