//! The binary: `--protocol-version` keeps working; `modes` prints the frequencies of a Gmsh
//! plate (reference: clamped plate lambda^2 = 10.2158, Leissa 1969, docs/REFERENCES.md s. 5)
//! and reports bad input with exit status 2.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_struct-fe"))
}

#[test]
fn protocol_version_flag() {
    let out = bin().arg("--protocol-version").output().unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        protocol::PROTOCOL_VERSION.to_string()
    );
}

#[test]
fn modes_of_a_gmsh_clamped_plate() {
    // a = 1 m, h = 1/80 m, 20 x 1 quads written as MSH 2.2
    let (nr, h) = (20usize, 1.0 / 80.0);
    let mut s = String::from("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n1 1 \"rim\"\n2 2 \"plate\"\n$EndPhysicalNames\n$Nodes\n");
    s += &format!("{}\n", 2 * (nr + 1));
    for i in 0..=nr {
        for j in 0..2 {
            s += &format!(
                "{} {} {} 0\n",
                2 * i + j + 1,
                i as f64 / nr as f64,
                j as f64 * h
            );
        }
    }
    s += &format!("$EndNodes\n$Elements\n{}\n", nr + 1);
    s += &format!("1 1 2 1 1 {} {}\n", 2 * nr + 1, 2 * nr + 2);
    for i in 0..nr {
        let n = |a: usize, b: usize| 2 * a + b + 1;
        s += &format!(
            "{} 3 2 2 1 {} {} {} {}\n",
            i + 2,
            n(i, 0),
            n(i + 1, 0),
            n(i + 1, 1),
            n(i, 1)
        );
    }
    s += "$EndElements\n";
    let path = std::env::temp_dir().join(format!("struct-fe-cli-{}.msh", std::process::id()));
    std::fs::write(&path, s).unwrap();
    let out = bin()
        .args([
            "modes",
            path.to_str().unwrap(),
            "--clamp",
            "rim",
            "--count",
            "1",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let omega: f64 = text
        .lines()
        .nth(1)
        .unwrap()
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let d = 200e9 * h.powi(3) / (12.0 * (1.0 - 0.09));
    let lambda2 = omega * (7850.0 * h / d).sqrt();
    assert!((lambda2 / 10.2158 - 1.0).abs() < 0.005, "{lambda2}");
    let out = bin()
        .args(["modes", path.to_str().unwrap(), "--clamp", "edge"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no group named \"edge\""));
    std::fs::remove_file(&path).unwrap();
}
