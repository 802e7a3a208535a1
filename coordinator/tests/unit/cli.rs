//! Integration tests of the `bubblefsi` binary: bad input gives a one-line `error: ...` and exit
//! status 2 without a panic or any run output; a valid case checks and runs.
//!
//! Every test works in its own temporary directory (process id + test name), which is also the
//! binary's current directory, so a stray `results/` would land there and be detected.

use crate::common::{bubblefsi_in, path_str, Table, TempDir};
use std::path::Path;
use std::process::Output;

/// The sample case shipped with the repository.
const SAMPLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../cases/rayleigh-free-field.toml"
);

pub(crate) fn sample_text() -> String {
    std::fs::read_to_string(SAMPLE).expect("the sample case is readable")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Checks a bad-input failure and returns its single stderr line.
fn assert_bad_input(what: &str, out: &Output) -> String {
    let stderr = text(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{what}: exit status {:?}, stderr:\n{stderr}",
        out.status
    );
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "{what}: panic:\n{stderr}"
    );
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "{what}: expected exactly one stderr line, got:\n{stderr}"
    );
    let line = lines[0];
    assert!(
        line.starts_with("error: ") && line.len() > "error: ".len(),
        "{what}: {line:?}"
    );
    line.to_string()
}

/// Whether a directory is absent or empty.
fn absent_or_empty(dir: &Path) -> bool {
    match std::fs::read_dir(dir) {
        Ok(mut entries) => entries.next().is_none(),
        Err(_) => !dir.exists(),
    }
}

/// Runs `check`, `run` and `run --out` on a case that must be rejected, checks each failure and
/// that `run` left no `results/` in the working directory; returns the `check` and `run`
/// messages. (Whether `--out` stays empty is checked in `bad_input_run_creates_no_output`.)
pub(crate) fn reject(tmp: &TempDir, case: &Path) -> Vec<String> {
    let out_dir = tmp.path().join("out");
    let mut messages = Vec::new();
    let c = case.as_os_str();
    let runs: [(&str, Vec<&std::ffi::OsStr>); 3] = [
        ("check", vec!["check".as_ref(), c]),
        ("run", vec!["run".as_ref(), c, "--quiet".as_ref()]),
        (
            "run --out",
            vec!["run".as_ref(), c, "--out".as_ref(), out_dir.as_os_str()],
        ),
    ];
    for (what, args) in runs {
        let out = bubblefsi_in(tmp.path(), &args);
        messages.push(assert_bad_input(what, &out));
        assert!(
            out.stdout.is_empty(),
            "{what}: stdout {:?}",
            text(&out.stdout)
        );
        assert!(
            !tmp.path().join("results").exists(),
            "{what}: a results/ directory was created"
        );
    }
    // `check` and `run` report the same problem
    assert_eq!(messages[0], messages[1]);
    assert_eq!(messages[1], messages[2]);
    messages
}

/// 1-based number of the first line of `text` starting with `prefix`.
fn line_of(text: &str, prefix: &str) -> usize {
    text.lines()
        .position(|l| l.trim_start().starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starting with {prefix:?}"))
        + 1
}

fn malformed_value() -> (String, usize) {
    let base = sample_text();
    let line = line_of(&base, "density_kg_m3");
    let text = base.replacen("density_kg_m3 = 1000.0", "density_kg_m3 = ", 1);
    assert_ne!(text, base);
    (text, line)
}

fn unterminated_string() -> (String, usize) {
    let base = sample_text();
    let line = line_of(&base, "geometry");
    let text = base.replacen(
        "geometry = \"axisymmetric\"",
        "geometry = \"axisymmetric",
        1,
    );
    assert_ne!(text, base);
    (text, line)
}

fn unknown_key() -> (String, usize) {
    let base = sample_text();
    let liquid = line_of(&base, "[liquid]");
    let text = base.replacen("[liquid]\n", "[liquid]\nviscosity = 1.0\n", 1);
    assert_ne!(text, base);
    (text, liquid + 1)
}

fn negative_radius() -> String {
    let base = sample_text();
    let text = base.replacen("initial_radius_m = 0.1485", "initial_radius_m = -0.1485", 1);
    assert_ne!(text, base);
    text
}

fn overlapping_wall() -> String {
    let base = sample_text();
    let text = base.replacen(
        "center_m = [0.0, 0.0, 0.0]",
        "center_m = [0.0, 0.0, 0.1]",
        1,
    );
    assert_ne!(text, base);
    format!("{text}\n[wall]\nkind = \"rigid-plane\"\n")
}

fn overlapping_body() -> String {
    format!(
        "{}\n[[body]]\nname = \"ball\"\nshape = \"sphere\"\ncenter_m = [0.0, 0.0, 0.2]\nradius_m = 0.1\n",
        sample_text()
    )
}

/// Checks that `msg` names `line N, column M` with the given N; returns M.
fn assert_line_column(msg: &str, line: usize) -> usize {
    let tag = format!("line {line}, column ");
    let at = msg
        .find(&tag)
        .unwrap_or_else(|| panic!("{msg:?} does not name {tag:?}"));
    let column: String = msg[at + tag.len()..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    let column: usize = column
        .parse()
        .unwrap_or_else(|_| panic!("no column in {msg:?}"));
    assert!(column >= 1, "{msg}");
    column
}

#[test]
fn malformed_toml_missing_value_names_line_and_column() {
    let tmp = TempDir::new("cli", "malformed_missing_value");
    let (text, line) = malformed_value();
    let case = tmp.write("case.toml", &text);
    for msg in reject(&tmp, &case) {
        assert_line_column(&msg, line);
        assert!(msg.contains("case.toml"), "{msg}");
    }
}

#[test]
fn malformed_toml_unterminated_string_names_line_and_column() {
    let tmp = TempDir::new("cli", "malformed_unterminated");
    let (text, line) = unterminated_string();
    let case = tmp.write("case.toml", &text);
    for msg in reject(&tmp, &case) {
        assert_line_column(&msg, line);
    }
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let tmp = TempDir::new("cli", "unknown_key");
    let (text, line) = unknown_key();
    let case = tmp.write("case.toml", &text);
    for msg in reject(&tmp, &case) {
        assert!(msg.contains("viscosity"), "{msg}");
        assert_eq!(assert_line_column(&msg, line), 1, "{msg}");
    }
}

#[test]
fn negative_radius_names_the_key() {
    let tmp = TempDir::new("cli", "negative_radius");
    let case = tmp.write("case.toml", &negative_radius());
    for msg in reject(&tmp, &case) {
        assert!(msg.contains("bubble.initial_radius_m"), "{msg}");
    }
}

#[test]
fn bubble_overlapping_the_wall_is_rejected() {
    let tmp = TempDir::new("cli", "overlap_wall");
    let case = tmp.write("case.toml", &overlapping_wall());
    for msg in reject(&tmp, &case) {
        assert!(msg.contains("overlaps the wall"), "{msg}");
    }
}

#[test]
fn bubble_overlapping_a_body_is_rejected() {
    let tmp = TempDir::new("cli", "overlap_body");
    let case = tmp.write("case.toml", &overlapping_body());
    for msg in reject(&tmp, &case) {
        assert!(msg.contains("ball") && msg.contains("overlaps"), "{msg}");
    }
}

#[test]
fn missing_case_file_names_the_path() {
    let tmp = TempDir::new("cli", "missing_file");
    let case = tmp.path().join("no-such-case.toml");
    for msg in reject(&tmp, &case) {
        assert!(msg.contains(&*case.to_string_lossy()), "{msg}");
    }
    // a relative path is named as given
    let rel: &std::ffi::OsStr = "nowhere/missing.toml".as_ref();
    let out = bubblefsi_in(tmp.path(), &["check".as_ref(), rel]);
    let msg = assert_bad_input("check (relative)", &out);
    assert!(msg.contains("nowhere/missing.toml"), "{msg}");
}

/// `run --out DIR` on bad input must not create run output (not even an empty `run.log`).
#[test]
fn bad_input_run_creates_no_output() {
    let tmp = TempDir::new("cli", "bad_input_no_output");
    let cases: Vec<(&str, Option<String>)> = vec![
        ("malformed", Some(malformed_value().0)),
        ("unterminated", Some(unterminated_string().0)),
        ("unknown-key", Some(unknown_key().0)),
        ("negative-radius", Some(negative_radius())),
        ("overlap-wall", Some(overlapping_wall())),
        ("overlap-body", Some(overlapping_body())),
        ("missing-file", None),
    ];
    let mut left_behind = Vec::new();
    for (name, text) in cases {
        let case = match &text {
            Some(t) => tmp.write(&format!("{name}.toml"), t),
            None => tmp.path().join("no-such-case.toml"),
        };
        let out_dir = tmp.path().join(format!("out-{name}"));
        let out = bubblefsi_in(
            tmp.path(),
            &[
                "run".as_ref(),
                case.as_os_str(),
                "--out".as_ref(),
                out_dir.as_os_str(),
            ],
        );
        assert_bad_input(name, &out);
        assert!(!tmp.path().join("results").exists(), "{name}: results/");
        if !absent_or_empty(&out_dir) {
            let files: Vec<String> = std::fs::read_dir(&out_dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            left_behind.push(format!("{name}: {files:?}"));
        }
    }
    assert!(
        left_behind.is_empty(),
        "run --out left files behind on bad input:\n{}",
        left_behind.join("\n")
    );
}

#[test]
fn check_prints_the_scales() {
    let tmp = TempDir::new("cli", "check_valid");
    let out = bubblefsi_in(tmp.path(), &["check", SAMPLE]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "stderr:\n{}", text(&out.stderr));
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("scales:") && l.contains("R_max")),
        "{stdout}"
    );
    assert!(absent_or_empty(&tmp.path().join("results")));
}

/// The sample with a short end time and cheap surfaces.
fn short_case() -> String {
    let mut out = String::new();
    for line in sample_text().lines() {
        if line.trim_start().starts_with("end_s") {
            out += "end_s = 0.05\n";
        } else {
            out += line;
            out += "\n";
        }
    }
    out + "\n[output]\nvtk_interval = 5\nrevolve_segments = 8\n"
}

#[test]
fn run_writes_the_run_directory() {
    let tmp = TempDir::new("cli", "run_valid");
    let case = tmp.write("short.toml", &short_case());
    let dir = tmp.path().join("out");
    let out = bubblefsi_in(
        tmp.path(),
        &[
            "run".as_ref(),
            case.as_os_str(),
            "--out".as_ref(),
            dir.as_os_str(),
            "--quiet".as_ref(),
        ],
    );
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        text(&out.stdout).contains("summary.json"),
        "stdout: {}",
        text(&out.stdout)
    );
    assert!(
        !tmp.path().join("results").exists(),
        "--out was given, but results/ was created"
    );

    // summary.json
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
            .expect("summary.json is JSON");
    assert_eq!(summary["status"], "completed", "{summary}");
    let length = summary["scales"]["length_m"]
        .as_f64()
        .expect("scales.length_m");
    assert!((length - 1.0).abs() < 1e-3, "R_max = {length}");
    let steps = summary["run"]["steps"].as_u64().expect("run.steps");
    assert!(steps > 0);

    // history.csv
    let history = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    let mut lines = history.lines();
    let header = lines.next().expect("a header");
    assert!(
        header.starts_with("step,t_s,dt_s,volume_m3,equivalent_radius_m"),
        "{header}"
    );
    let columns = header.split(',').count();
    let rows: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).collect();
    assert!(rows.len() >= 2, "{} data rows", rows.len());
    for row in &rows {
        assert_eq!(row.split(',').count(), columns, "{row}");
    }

    // ParaView files
    assert!(dir.join("bubble.pvd").is_file());
    let vtp = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "vtp")
        })
        .count();
    assert!(vtp >= 1, "no .vtp file");

    // the resolved case and the log
    let resolved = std::fs::read_to_string(dir.join("case.resolved.toml")).unwrap();
    let table: toml::Table = toml::from_str(&resolved).expect("case.resolved.toml is TOML");
    assert_eq!(table["output"]["vtk_interval"].as_integer(), Some(5));
    assert!(dir.join("run.log").is_file());
}

/// A case file of the repository's `cases/`.
pub(crate) fn repo_case(name: &str) -> String {
    format!("{}/../cases/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn modes_tabulates_dry_and_wet_frequencies_against_the_bubble_period() {
    // the steel plate of the seed paper's mass: its first wet period is about 2.2 ms
    // (cases/README.md, from the run's turning points) against the bubble's 15 ms
    let tmp = TempDir::new("cli", "modes");
    let dir = tmp.path().join("modes");
    let out = bubblefsi_in(
        tmp.path(),
        &[
            "modes",
            &repo_case("plate-steel-damped.toml"),
            "--count",
            "3",
            "--out",
            path_str(&dir),
        ],
    );
    assert_eq!(out.status.code(), Some(0), "stderr:\n{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("| mode | dry (Hz) | dry shape | wet (Hz) | wet shape |"));
    let table = Table::read(&dir.join("modes.csv"));
    assert_eq!(table.rows.len(), 3);
    for row in 0..3 {
        assert_eq!(table.text(row, "body"), "plate");
        // the liquid only adds mass
        assert!(
            table.num(row, "wet_hz") < table.num(row, "dry_hz"),
            "mode {row}"
        );
    }
    // the plate's first two flexural modes, as their shapes say
    assert_eq!(table.text(0, "wet_shape"), "0 nodal circles");
    assert_eq!(table.text(1, "wet_shape"), "1 nodal circle");
    let first = table.num(0, "wet_period_s");
    assert!(
        (first / 2.2e-3 - 1.0).abs() < 0.05,
        "first wet period {first} s"
    );
    assert!(table.num(0, "wet_period_over_bubble_period") < 0.2);
    assert!(dir.join("modes.md").is_file());
    for figure in ["modes_plate.svg", "modes_plate.png"] {
        let len = std::fs::metadata(dir.join(figure)).map_or(0, |m| m.len());
        assert!(len > 1000, "{figure}: {len} bytes");
    }
    assert!(absent_or_empty(&tmp.path().join("results")));
}

#[test]
fn modes_of_a_case_without_finite_elements_is_bad_input() {
    let tmp = TempDir::new("cli", "modes_rigid");
    let out = bubblefsi_in(tmp.path(), &["modes", &repo_case("sphere-1.5-moving.toml")]);
    let line = assert_bad_input("modes of a rigid sphere", &out);
    assert!(line.contains("no finite-element structure"), "{line}");
    let out = bubblefsi_in(
        tmp.path(),
        &["modes", &repo_case("wetted-plate.toml"), "--count", "0"],
    );
    assert_bad_input("modes --count 0", &out);
    assert!(absent_or_empty(&tmp.path().join("results")));
}
