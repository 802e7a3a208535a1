//! Validation that sees what the solver will do (issue 22 items 3 to 5): resolutions whose
//! dense operators cannot be allocated, overlapping and nested bodies, scales and steps
//! outside what double precision and the models support. Each case is refused by `check`,
//! `run` and `run --out` with the same one-line error (exit status 2, no output), naming the
//! key, the value and the accepted range or the estimate. And every shipped case checks.

use crate::cli::{reject, sample_text};
use crate::common::{bubblefsi_in, root, TempDir};

/// The free-field sample with `extra` appended (bodies, a `[numerics]` table).
fn sample_with(extra: &str) -> String {
    format!("{}\n{extra}\n", sample_text())
}

/// The sample with `from` replaced by `to` (which must be in it).
fn sample_replacing(from: &str, to: &str) -> String {
    let base = sample_text();
    let text = base.replacen(from, to, 1);
    assert_ne!(text, base, "{from:?} is not in the sample");
    text
}

/// A sphere body `name` centred on the axis at `z` m with radius `a` m.
fn sphere(name: &str, z: f64, a: f64, segments: usize) -> String {
    format!("[[body]]\nname = \"{name}\"\nshape = \"sphere\"\ncenter_m = [0.0, 0.0, {z:?}]\nradius_m = {a:?}\nsegments = {segments}\n")
}

/// Refuses `text`, checks every message starts with `key` and contains each of `words`.
fn refused(test: &str, text: &str, key: &str, words: &[&str]) -> String {
    let tmp = TempDir::new("limits", test);
    let case = tmp.write("case.toml", text);
    let messages = reject(&tmp, &case);
    let msg = &messages[0];
    assert!(
        msg.starts_with("error: ") && msg.contains(&format!(": {key}: ")),
        "expected the key {key}: {msg}"
    );
    for w in words {
        assert!(msg.contains(w), "{w:?} missing in {msg}");
    }
    msg.clone()
}

#[test]
fn a_million_body_segments_are_refused_with_the_memory_estimate() {
    // the run used to abort allocating 8.0e12 bytes in CardinalSpline::new
    let msg = refused(
        "million_segments",
        &sample_with(&sphere("ball", 5.0, 1.0, 1_000_000)),
        "body[0].segments",
        &["1000026 nodes", "TB", "at most 4000 nodes"],
    );
    // n^2 x 8 x 6 = 4.8e13 bytes
    assert!(msg.contains("48.0 TB"), "{msg}");
}

#[test]
fn a_structure_whose_dense_added_mass_exceeds_the_memory_is_refused() {
    let memory_kib: f64 = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            m.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(f64::INFINITY);
    // 3901 wetted nodes, 3901 x 65 mesh nodes: ~34 GB of dense added mass and Woodbury columns
    let text = sample_with(&format!(
        "{}motion = \"structure\"\n[body.structure]\nkind = \"fe\"\nthickness_m = 0.05\nyoungs_modulus_pa = 2.0e11\npoisson_ratio = 0.3\ndensity_kg_m3 = 7850.0\nthickness_elements = 64\n",
        sphere("shell", 5.0, 1.0, 3900)
    ));
    if memory_kib * 1024.0 < 3.3e10 {
        refused(
            "structure_memory",
            &text,
            "body[0].segments",
            &["structure \"shell\"", "GB", "this machine's"],
        );
    } else {
        let r = coordinator::case::resolve_str(&text);
        assert!(r.is_ok(), "{r:?}");
    }
}

#[test]
fn nested_bodies_are_refused_naming_both() {
    let outer = sphere("outer", 5.0, 2.0, 32);
    let inner = sphere("inner", 5.0, 0.5, 16);
    refused(
        "nested",
        &sample_with(&format!("{outer}{inner}")),
        "body[1].name",
        &["body \"inner\" lies inside body \"outer\""],
    );
    refused(
        "nested_reversed",
        &sample_with(&format!("{inner}{outer}")),
        "body[1].name",
        &["body \"outer\" contains body \"inner\""],
    );
}

#[test]
fn overlapping_bodies_are_refused_naming_both() {
    refused(
        "overlap_spheres",
        &sample_with(&format!(
            "{}{}",
            sphere("a", 5.0, 1.0, 32),
            sphere("b", 6.0, 1.0, 32)
        )),
        "body[1].name",
        &["body \"b\" crosses or touches body \"a\""],
    );
    // a disk cutting through a sphere
    let disk = "[[body]]\nname = \"plate\"\nshape = \"disk\"\ncenter_m = [0.0, 0.0, 4.2]\nradius_m = 2.0\nthickness_m = 0.2\n";
    refused(
        "overlap_disk",
        &sample_with(&format!("{}{disk}", sphere("ball", 5.0, 1.2, 32))),
        "body[1].name",
        &["body \"plate\" crosses or touches body \"ball\""],
    );
    // touching at the axis
    refused(
        "touching",
        &sample_with(&format!(
            "{}{}",
            sphere("a", 5.0, 1.0, 32),
            sphere("b", 7.0, 1.0, 32)
        )),
        "body[1].name",
        &["\"b\" crosses or touches body \"a\""],
    );
    // well apart: accepted
    let apart = sample_with(&format!(
        "{}{}",
        sphere("a", 5.0, 1.0, 32),
        sphere("b", 8.0, 1.0, 32)
    ));
    let r = coordinator::case::resolve_str(&apart);
    assert!(r.is_ok(), "{r:?}");
}

#[test]
fn a_bubble_inside_a_body_is_refused_naming_it() {
    refused(
        "bubble_inside",
        &sample_with(&sphere("tank", 0.0, 3.0, 32)),
        "body[0].name",
        &["the bubble lies inside body \"tank\""],
    );
}

#[test]
fn absurd_scales_are_refused_with_the_range() {
    refused(
        "radius_huge",
        &sample_replacing("initial_radius_m = 0.1485", "initial_radius_m = 1e200"),
        "bubble.initial_radius_m",
        &["1e200 m", "[1e-6, 1e3] m"],
    );
    refused(
        "radius_tiny",
        &sample_replacing("initial_radius_m = 0.1485", "initial_radius_m = 1e-300"),
        "bubble.initial_radius_m",
        &["1e-300 m", "[1e-6, 1e3] m"],
    );
    refused(
        "gas_pressure_huge",
        &sample_replacing(
            "initial_gas_pressure_pa = 1.0e7",
            "initial_gas_pressure_pa = 1e300",
        ),
        "bubble.initial_gas_pressure_pa",
        &["1.000e295", "[0, 1e6]", "R_max"],
    );
    // a charge whose similitude radius is absurd names the charge's key
    let charge = sample_replacing(
        "initial_radius_m = 0.1485\ninitial_gas_pressure_pa = 1.0e7\npolytropic_index = 1.25\n",
        "polytropic_index = 1.25\n[bubble.charge]\nexplosive = \"TNT\"\nmass_kg = 1e30\ndepth_m = 0.1\n",
    )
    .replace("ambient_pressure_pa = 1.0e5", "ambient_pressure_pa = 100062.0");
    refused(
        "charge_huge",
        &charge,
        "bubble.charge.mass_kg",
        &["[1e-6, 1e3] m"],
    );
}

#[test]
fn steps_that_could_never_finish_are_refused() {
    for key in ["dt_max", "dphi_max"] {
        refused(
            &format!("tiny_{key}"),
            &sample_with(&format!("[numerics]\n{key} = 1e-300\n")),
            &format!("numerics.{key}"),
            &[
                "1e-300 is below the accepted floor 1e-5",
                "max_steps 200000",
            ],
        );
    }
    // raising max_steps does not let a step below the fluid's underflow through
    refused(
        "tiny_dt_many_steps",
        &sample_with("[numerics]\ndt_max = 1e-300\nmax_steps = 1000000000000000\n"),
        "numerics.dt_max",
        &["below the accepted floor 1e-12", "step underflow"],
    );
    // a run longer than max_steps steps of dt_max
    refused(
        "end_unreachable",
        &sample_replacing("end_s = 0.21", "end_s = 1.0e4"),
        "time.end_s",
        &["could never finish"],
    );
}

#[test]
fn every_shipped_case_checks() {
    let tmp = TempDir::new("limits", "shipped");
    let mut cases: Vec<_> = std::fs::read_dir(root().join("cases"))
        .expect("cases/ is readable")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 20, "{cases:?}");
    for case in &cases {
        let out = bubblefsi_in(tmp.path(), &["check".as_ref(), case.as_os_str()]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}: {}",
            case.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
