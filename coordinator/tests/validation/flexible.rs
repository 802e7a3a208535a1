//! The seed paper's flexible sphere and deforming plate (`kind = "fe"` in the case file) from the
//! command line, with the finite-element structure in the fluid process and in the `struct-fe`
//! process (identical histories, bit for bit), and a structure program whose mesh does not match
//! the body refused by name.

use std::path::{Path, PathBuf};

use crate::common;

use crate::common::{root, shm_entries_of};

fn temp(name: &str) -> PathBuf {
    common::temp("flexible", name)
}

fn struct_fe() -> PathBuf {
    common::built("struct-fe", "struct-fe")
}

/// Runs `bubblefsi run CASE --quiet ARGS --out OUT` and asserts that the run left nothing in
/// `/dev/shm` (its iceoryx2 prefixes start with "bfsi<coordinator pid>x").
fn bubblefsi_run(case: &Path, args: &[&str], out: &Path) -> std::process::Output {
    let child = common::bubblefsi_command()
        .arg("run")
        .arg(case)
        .arg("--quiet")
        .args(args)
        .arg("--out")
        .arg(out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let prefix = format!("bfsi{}x", child.id());
    let output = child.wait_with_output().unwrap();
    let left = shm_entries_of(&prefix);
    assert!(left.is_empty(), "left in /dev/shm: {left:?}");
    output
}

/// A case of `cases/` cut short (`end` replaced by `short`), into `dir`.
fn short_case(dir: &Path, case: &str, end: &str, short: &str) -> PathBuf {
    let path = dir.join("case.toml");
    let text = std::fs::read_to_string(root().join("cases").join(case)).unwrap();
    assert!(text.contains(end), "{case}: no {end}");
    std::fs::write(&path, text.replace(end, short)).unwrap();
    path
}

/// Runs `case` with the structure in process and in the struct-fe process and asserts that
/// both complete with identical histories (bit for bit); returns the histories' line count.
fn in_process_and_process_agree(dir: &Path, case: &Path) -> usize {
    struct_fe();
    for mode in ["in-process", "process"] {
        let out = bubblefsi_run(case, &["--structure", mode], &dir.join(mode));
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
    assert_eq!(a, b, "the two histories differ");
    a.lines().count()
}

#[test]
fn flexible_sphere_in_process_and_in_struct_fe_agree_bit_for_bit() {
    let dir = temp("modes");
    // the first 3 ms: the impulsive start and the first ringing of the shell
    let case = short_case(
        &dir,
        "sphere-1.5-flexible.toml",
        "end_s = 0.0365",
        "end_s = 0.003",
    );
    assert!(in_process_and_process_agree(&dir, &case) > 30);
    // the structure file served by struct-fe: a free FE sphere with gravity, no damping
    let file = std::fs::read_to_string(dir.join("process/structure-sphere.toml")).unwrap();
    for needle in [
        "kind = \"fe\"",
        "mesh = \"sphere\"",
        "circumferential_elements = 64",
        "gravity_m_s2 = [0.0, 0.0, -9.81]",
        "rayleigh_alpha_per_s = 0.0",
        "rayleigh_beta_s = 0.0",
    ] {
        assert!(file.contains(needle), "{needle} not in\n{file}");
    }
    assert!(!file.contains("supports"), "{file}");
    crate::common::remove_outputs(&dir);
}

/// The seed paper's plate (`kind = "fe"` on a disk): struct-fe serves the plate's wetted face
/// nodes only, the coordinator keeps the rigid part of the disk fixed; in process and in the
/// struct-fe process alike, and the plate moves.
#[test]
fn fe_plate_in_process_and_in_struct_fe_agree_bit_for_bit() {
    let dir = temp("plate");
    let case = short_case(
        &dir,
        "plate-flexible.toml",
        "end_s = 0.025 ",
        "end_s = 0.0015 ",
    );
    assert!(in_process_and_process_agree(&dir, &case) > 20);
    let file = std::fs::read_to_string(dir.join("process/structure-plate.toml")).unwrap();
    for needle in [
        "mesh = \"plate\"",
        "wetted_group = \"faces\"",
        "[[fe.supports]]\ngroup = \"edge\"\nfix_r = true\nfix_z = true",
        "radial_elements = 20",
        "flexible_radius_m = 0.47201225",
        "rayleigh_beta_s = 0.0",
    ] {
        assert!(file.contains(needle), "{needle} not in\n{file}");
    }
    assert!(!file.contains("gravity"), "{file}");
    // the plate's centre has moved away from the bubble (up) by the end
    let history = std::fs::read_to_string(dir.join("process/history.csv")).unwrap();
    let names: Vec<&str> = history.lines().next().unwrap().split(',').collect();
    let c = names
        .iter()
        .position(|n| *n == "uz_plate-centre_m")
        .unwrap();
    let last: f64 = history
        .lines()
        .last()
        .unwrap()
        .split(',')
        .nth(c)
        .unwrap()
        .parse()
        .unwrap();
    assert!(last > 1e-4, "plate centre displacement {last} m");
    crate::common::remove_outputs(&dir);
}

#[test]
fn a_structure_whose_nodes_are_not_the_body_nodes_is_refused() {
    let program = struct_fe();
    let dir = temp("mismatch");
    let case = short_case(
        &dir,
        "sphere-1.5-flexible.toml",
        "end_s = 0.0365",
        "end_s = 0.003",
    );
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
    crate::common::remove_outputs(&dir);
}
