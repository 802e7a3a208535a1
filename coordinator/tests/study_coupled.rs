//! Issue 5, acceptance 4: `bubblefsi study` on a coupled case (the moving sphere, its rigid
//! structure in process) runs a ladder refining the fluid, the DP tolerance and the coupling
//! tolerances together, writes study.csv with the coupled columns, the plot and study.md naming
//! the recommended level.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn coupled_study_writes_the_table_and_names_a_level() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = std::env::temp_dir().join(format!("bubblefsi-study-coupled-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    // shortened (and coarsened) copy of the moving sphere: just past the first collapse
    // (minimum volume near 0.0349 s, peak pressure near 0.0351 s)
    let text = std::fs::read_to_string(root.join("cases/sphere-1.5-moving.toml")).unwrap();
    assert!(text.contains("end_s = 0.0365") && text.contains("segments = 64"));
    let text = text
        .replace("end_s = 0.0365", "end_s = 0.0356")
        .replace("segments = 64", "segments = 48")
        + "\n[numerics]\nbubble_segments = 16\n";
    let case = out.join("short-moving.toml");
    std::fs::write(&case, text).unwrap();
    let dir = out.join("study");
    let run = Command::new(env!("CARGO_BIN_EXE_bubblefsi"))
        .args(["study"])
        .arg(&case)
        .args(["--levels", "2", "--out"])
        .arg(&dir)
        .current_dir(&root)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    println!("{csv}");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    // the fluid-only columns come first, unchanged
    assert_eq!(
        header[..6],
        [
            "level",
            "bubble_segments",
            "tolerance",
            "wall_s",
            "steps",
            "reference"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r.len(), header.len());
    }
    let num = |r: &[&str], name: &str| -> f64 {
        let v: f64 = r[col(name)]
            .parse()
            .unwrap_or_else(|_| panic!("{name}: {:?}", r[col(name)]));
        assert!(v.is_finite(), "{name} = {v}");
        v
    };
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(num(r, "level"), i as f64);
        assert_eq!(r[col("reference")], "finest-level");
        for name in [
            "wall_s",
            "peak_pressure_pa:sphere-top",
            "rel_error_peak_pressure_pa:sphere-top",
            "time_of_min_volume_s",
            "rel_error_time_of_min_volume_s",
            "relative_tolerance",
            "structure_tolerance_m",
            "coupling_windows",
            "max_rel_error_peak_period",
        ] {
            let v = num(r, name);
            assert!(v >= 0.0, "{name} = {v}");
        }
        assert!(num(r, "peak_pressure_pa:sphere-top") > 1e5);
    }
    // the ladder refines everything together
    let (a, b) = (&rows[0], &rows[1]);
    assert!(num(a, "bubble_segments") < num(b, "bubble_segments"));
    assert_eq!(num(b, "bubble_segments"), 16.0);
    assert!(num(a, "body_segments:sphere") < num(b, "body_segments:sphere"));
    assert_eq!(num(b, "body_segments:sphere"), 48.0);
    for name in ["tolerance", "relative_tolerance", "structure_tolerance_m"] {
        assert!((num(a, name) / num(b, name) - 10.0).abs() < 1e-9, "{name}");
    }
    assert_eq!(num(b, "max_rel_error_peak_period"), 0.0);
    let recommended: Vec<usize> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r[col("recommended")] == "true")
        .map(|(i, _)| i)
        .collect();
    assert_eq!(recommended.len(), 1, "{csv}");
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    let named = format!("Recommended resolution: level {}", recommended[0]);
    assert!(md.contains(&named), "{md}");
    assert!(stdout.contains(&named), "{stdout}");
    for ext in ["svg", "png"] {
        let p = dir.join(format!("study_error_vs_time.{ext}"));
        assert!(std::fs::metadata(&p).unwrap().len() > 0, "{}", p.display());
    }
    let _ = std::fs::remove_dir_all(&out);
}
