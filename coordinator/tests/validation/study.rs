//! `bubblefsi study cases/rayleigh-free-field.toml` shows convergence (the error against
//! Rayleigh-Plesset falls with resolution at a measured order) and writes its CSV and plot.

use crate::common::{bubblefsi_ok, path_str, Table};

#[test]
fn free_field_study_converges_at_a_measured_order() {
    let out = std::env::temp_dir().join(format!("bubblefsi-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    bubblefsi_ok(&[
        "study",
        "cases/rayleigh-free-field.toml",
        "--levels",
        "4",
        "--out",
        path_str(&out),
    ]);
    let table = Table::read(&out.join("study.csv"));
    let rows = &table.rows;
    assert_eq!(rows.len(), 4);
    let errors: Vec<f64> = (0..4).map(|i| table.num(i, "max_radius_error_m")).collect();
    println!("max |R - R_RP| per level: {errors:?}");
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "error does not fall: {errors:?}");
    }
    // the spline BEM is fourth order in space; the finest pair must show at least third order
    let last_order = table.num(3, "order_max_radius_error");
    assert!(last_order > 3.0, "measured order {last_order}");
    let svg = std::fs::read_to_string(out.join("study_error_vs_time.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("R_RP"));
    crate::common::remove_outputs(&out);
}
