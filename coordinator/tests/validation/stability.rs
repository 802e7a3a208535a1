//! `bubblefsi stability` writes the stability table of the coupling schemes. On the moving sphere
//! made 100 times lighter (added-mass ratio about 7) plain explicit coupling is reported unstable
//! (the added-mass instability) and IQN-ILS stable; the command still exits 0 (the instability is
//! the result). A rigid body has no `stiff` variant.

use crate::common::{bubblefsi, bubblefsi_ok, path_str, Table};

#[test]
fn light_sphere_is_unstable_explicitly_and_stable_with_iqn_ils() {
    let out = std::env::temp_dir().join(format!("bubblefsi-stability-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let output = bubblefsi_ok(&[
        "stability",
        "cases/sphere-1.5-moving.toml",
        "--end-fraction",
        "0.04",
        "--variants",
        "stiff,light",
        "--schemes",
        "explicit,iqn-ils",
        "--structure",
        "in-process",
        "--out",
        path_str(&out),
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("| variant | scheme | status |"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("stability.csv")).unwrap();
    assert!(out.join("stability.md").is_file());
    assert!(!csv.to_lowercase().contains("nan"), "{csv}");
    let table = Table::read(&out.join("stability.csv"));
    assert_eq!(
        table.header,
        [
            "variant",
            "scheme",
            "status",
            "reason",
            "windows",
            "mean_iterations",
            "max_iterations",
            "wall_s",
            "time_reached_s",
            "end_time_s",
            "message"
        ]
    );
    let rows = &table.rows;
    let keys: Vec<(&str, &str, &str)> = rows
        .iter()
        .map(|r| (r[0].as_str(), r[1].as_str(), r[2].as_str()))
        .collect();
    assert_eq!(
        keys,
        [
            ("stiff", "explicit", "skipped"),
            ("stiff", "iqn-ils", "skipped"),
            ("light", "explicit", "unstable"),
            ("light", "iqn-ils", "stable"),
        ],
        "{csv}"
    );
    assert_eq!(table.text(2, "reason"), "diverged", "{csv}");
    assert!(
        table
            .text(2, "message")
            .contains("explicit coupling diverges"),
        "{csv}"
    );
    let (windows, mean) = (table.num(3, "windows"), table.num(3, "mean_iterations"));
    let (reached, end) = (table.num(3, "time_reached_s"), table.num(3, "end_time_s"));
    assert!(windows > 0.0 && mean >= 1.0, "{csv}");
    assert!((end - 0.04 * 0.0365).abs() < 1e-12, "{csv}");
    assert!((reached - end).abs() < 1e-9 * end.max(1.0), "{csv}");
    crate::common::remove_outputs(&out);
}

#[test]
fn bad_input_exits_with_status_2() {
    for args in [
        vec!["cases/sphere-1.5-moving.toml", "--end-fraction", "0"],
        vec!["cases/sphere-1.5-moving.toml", "--variants", "heavy"],
        vec!["cases/sphere-1.5-fixed.toml"],
    ] {
        let output = bubblefsi(
            &[
                &["stability"][..],
                &args,
                &["--out", "/nonexistent/never-written"],
            ]
            .concat(),
        );
        assert_eq!(output.status.code(), Some(2), "{args:?}");
    }
}
