//! Issue 2, acceptance 2: `bubblefsi study cases/rayleigh-free-field.toml` shows convergence
//! (the error against Rayleigh-Plesset falls with resolution at a measured order) and writes
//! its CSV and plot.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn free_field_study_converges_at_a_measured_order() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = std::env::temp_dir().join(format!("bubblefsi-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_bubblefsi"))
        .args([
            "study",
            "cases/rayleigh-free-field.toml",
            "--levels",
            "4",
            "--out",
        ])
        .arg(&out)
        .current_dir(&root)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (err_col, order_col) = (col("max_radius_error_m"), col("order_max_radius_error"));
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    let errors: Vec<f64> = rows.iter().map(|r| r[err_col].parse().unwrap()).collect();
    println!("max |R - R_RP| per level: {errors:?}");
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "error does not fall: {errors:?}");
    }
    // the spline BEM is fourth order in space; the finest pair must show at least third order
    let last_order: f64 = rows[3][order_col].parse().unwrap();
    assert!(last_order > 3.0, "measured order {last_order}");
    let svg = std::fs::read_to_string(out.join("study_error_vs_time.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("R_RP"));
    let _ = std::fs::remove_dir_all(&out);
}
