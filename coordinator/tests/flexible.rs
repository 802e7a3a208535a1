//! Issue 5, first step: the seed paper's flexible sphere (`kind = "fe"` in the case file) from
//! the command line, with the finite-element structure in the fluid process and in the
//! `struct-fe` process (identical histories, bit for bit), and a structure program whose mesh
//! does not match the body refused by name.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

use common::{root, shm_entries};

fn temp(name: &str) -> PathBuf {
    common::temp("flexible", name)
}

fn struct_fe() -> PathBuf {
    common::built("struct-fe", "struct-fe")
}

fn bubblefsi_run(case: &Path, args: &[&str], out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bubblefsi"))
        .arg("run")
        .arg(case)
        .arg("--quiet")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// cases/sphere-1.5-flexible.toml cut to its first 3 ms (the impulsive start and the first
/// ringing of the shell: about 60 windows of about 8 iterations).
fn short_flexible_case(dir: &Path) -> PathBuf {
    let case = dir.join("case.toml");
    let text = std::fs::read_to_string(root().join("cases/sphere-1.5-flexible.toml"))
        .unwrap()
        .replace("end_s = 0.0365", "end_s = 0.003");
    assert!(text.contains("end_s = 0.003"));
    std::fs::write(&case, text).unwrap();
    case
}

#[test]
fn flexible_sphere_in_process_and_in_struct_fe_agree_bit_for_bit() {
    struct_fe();
    let dir = temp("modes");
    let case = short_flexible_case(&dir);
    for mode in ["in-process", "process"] {
        let out = bubblefsi_run(&case, &["--structure", mode], &dir.join(mode));
        assert!(
            out.status.success(),
            "{mode}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(mode).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary["status"], "completed", "{mode}: {summary}");
        assert_eq!(summary["stop_reason"], "end-time");
        assert!(summary["run"]["coupling_iterations"].as_f64().unwrap() >= 1.0);
    }
    let read = |m: &str| std::fs::read_to_string(dir.join(m).join("history.csv")).unwrap();
    let (a, b) = (read("in-process"), read("process"));
    assert!(a.lines().count() > 30, "{a}");
    assert_eq!(a, b, "the two histories differ");
    // the structure file served by struct-fe: a free FE sphere with gravity, no damping
    let file = std::fs::read_to_string(dir.join("process/structure-sphere.toml")).unwrap();
    for needle in [
        "kind = \"fe\"",
        "mesh = \"sphere\"",
        "circumferential_elements = 64",
        "gravity_m_s2 = [0.0, 0.0, -9.81e0]",
        "rayleigh_alpha_per_s = 0.0",
        "rayleigh_beta_s = 0.0",
    ] {
        assert!(file.contains(needle), "{needle} not in\n{file}");
    }
    assert!(!file.contains("supports"), "{file}");
    assert!(shm_entries()
        .iter()
        .all(|n| !n.contains(&format!("bfsi{}", std::process::id()))));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_structure_whose_nodes_are_not_the_body_nodes_is_refused() {
    let program = struct_fe();
    let dir = temp("mismatch");
    let case = short_flexible_case(&dir);
    // the case's sphere, 1 % larger: same node count, other coordinates
    let wrong = dir.join("wrong.toml");
    std::fs::write(
        &wrong,
        r#"kind = "fe"
[fe]
mesh = "sphere"
[fe.material]
youngs_modulus_pa = 9.5e9
poisson_ratio = 0.3
density_kg_m3 = 60000.0
[fe.sphere]
inner_radius_m = 1.76
outer_radius_m = 1.792
circumferential_elements = 64
thickness_elements = 1
"#,
    )
    .unwrap();
    let cmd = format!("{} serve {}", program.display(), wrong.display());
    let out = bubblefsi_run(&case, &["--structure-cmd", &cmd], &dir.join("run"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(
        stderr.contains("wetted node 0") && stderr.contains("body 'sphere'"),
        "{stderr}"
    );
    assert!(shm_entries()
        .iter()
        .all(|n| !n.contains(&format!("bfsi{}", std::process::id()))));
    let _ = std::fs::remove_dir_all(&dir);
}
