//! Issue 5, acceptance 3: `bubblefsi stability` writes the stability table of the coupling
//! schemes. On the moving sphere made 100 times lighter (added-mass ratio about 7) plain
//! explicit coupling is reported unstable (the added-mass instability) and IQN-ILS stable; the
//! command still exits 0 (the instability is the result). A rigid body has no `stiff` variant.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn light_sphere_is_unstable_explicitly_and_stable_with_iqn_ils() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = std::env::temp_dir().join(format!("bubblefsi-stability-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let output = Command::new(env!("CARGO_BIN_EXE_bubblefsi"))
        .args([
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
        ])
        .arg(&out)
        .current_dir(&root)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("| variant | scheme | status |"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("stability.csv")).unwrap();
    assert!(out.join("stability.md").is_file());
    assert!(!csv.to_lowercase().contains("nan"), "{csv}");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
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
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.splitn(header.len(), ',').map(String::from).collect())
        .collect();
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
    let explicit = &rows[2];
    assert_eq!(explicit[3], "diverged", "{csv}");
    assert!(explicit[10].contains("explicit coupling diverges"), "{csv}");
    let iqn = &rows[3];
    let windows: u64 = iqn[4].parse().unwrap();
    let mean: f64 = iqn[5].parse().unwrap();
    let reached: f64 = iqn[8].parse().unwrap();
    let end: f64 = iqn[9].parse().unwrap();
    assert!(windows > 0 && mean >= 1.0, "{csv}");
    assert!((end - 0.04 * 0.0365).abs() < 1e-12, "{csv}");
    assert!((reached - end).abs() < 1e-9 * end.max(1.0), "{csv}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_input_exits_with_status_2() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    for args in [
        vec!["cases/sphere-1.5-moving.toml", "--end-fraction", "0"],
        vec!["cases/sphere-1.5-moving.toml", "--variants", "heavy"],
        vec!["cases/sphere-1.5-fixed.toml"],
    ] {
        let output = Command::new(env!("CARGO_BIN_EXE_bubblefsi"))
            .arg("stability")
            .args(&args)
            .args(["--out", "/nonexistent/never-written"])
            .current_dir(&root)
            .output()
            .unwrap();
        assert_eq!(output.status.code(), Some(2), "{args:?}");
    }
}
