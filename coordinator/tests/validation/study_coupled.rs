//! `bubblefsi study` on a coupled case (the moving sphere, its rigid structure in process) runs a
//! ladder refining the fluid, the DP tolerance and the coupling tolerances together, writes
//! study.csv with the coupled columns, the plot and study.md naming the recommended level.

use crate::common;

use crate::common::{bubblefsi_ok, path_str, root, Table};

#[test]
fn coupled_study_writes_the_table_and_names_a_level() {
    let root = root();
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
    let run = bubblefsi_ok(&[
        "study",
        path_str(&case),
        "--levels",
        "2",
        "--out",
        path_str(&dir),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    println!("{csv}");
    let table = Table::read(&dir.join("study.csv"));
    let header = &table.header;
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
    let rows = &table.rows;
    assert_eq!(rows.len(), 2);
    for r in rows {
        assert_eq!(r.len(), header.len());
    }
    for i in 0..rows.len() {
        assert_eq!(table.num(i, "level"), i as f64);
        assert_eq!(table.text(i, "reference"), "finest-level");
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
            let v = table.num(i, name);
            assert!(v >= 0.0, "{name} = {v}");
        }
        assert!(table.num(i, "peak_pressure_pa:sphere-top") > 1e5);
    }
    // the ladder refines everything together
    let num = |row: usize, name: &str| table.num(row, name);
    let (a, b) = (0, 1);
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
        .filter(|(i, _)| table.text(*i, "recommended") == "true")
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
    crate::common::remove_outputs(&out);
}

/// The same study on the plate: with its high modes damped (`cases/plate-flexible-damped.toml`,
/// whose ringing after the impulsive start no longer carries an unconverged phase into the
/// touchdown pressure), `bubblefsi study --levels 3` resolves both peak pressures and the touchdown
/// time to 1 % at the case's resolution (level 1) and recommends it. The four-level study in
/// BENCHMARKS.md has levels 1-3 within 0.42 % of one another.
///
/// A study (about a minute of release build on an idle machine, several under load), so not
/// in CI's test run: `cargo test --workspace --test validation damped_plate_study -- --ignored`.
#[test]
#[ignore = "a convergence study (a minute or more): run with --ignored"]
fn damped_plate_study_resolves_its_peak_pressures_at_the_case_resolution() {
    let dir = common::temp("study-coupled", "damped-plate");
    let case = root().join("cases/plate-flexible-damped.toml");
    bubblefsi_ok(&[
        "study",
        path_str(&case),
        "--levels",
        "3",
        "--out",
        path_str(&dir),
    ]);
    let table = Table::read(&dir.join("study.csv"));
    println!("{}", std::fs::read_to_string(dir.join("study.md")).unwrap());
    for level in [1, 2] {
        for q in [
            "rel_error_peak_pressure_pa:plate-centre",
            "rel_error_peak_pressure_pa:plate-half",
        ] {
            let e = table.num(level, q);
            assert!(e < 0.01, "level {level}: {q} = {e}");
        }
        let e = table.num(level, "rel_error_jet_impact_time_s");
        assert!(e < 1e-3, "level {level}: touchdown error {e}");
    }
    assert_eq!(table.text(1, "recommended"), "true");
    crate::common::remove_outputs(&dir);
}
