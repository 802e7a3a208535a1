//! The NaN guard end to end: a run whose state goes non-finite stops at that step naming the
//! quantity and the step, with exit status 1 and summary.json saying so, and no NaN or inf in
//! any output file. No valid case gets there any more (validation refuses the scales that did),
//! so the fluid's test-only fault injection (`fluid_bem::io::fault`, debug builds) poisons one
//! quantity of its diagnostics at one step, before the tracker and the outputs see it.
//!
//! And the scan that every run-producing test applies to its outputs
//! (`common::non_finite_in_outputs`, from `TempDir`'s drop and `common::remove_outputs`).

use crate::common::{self, bubblefsi_command, non_finite_in_text, TempDir};
use std::time::{Duration, Instant};

/// The free-field bubble at the coarsest mesh, a surface at every step.
fn tiny_case() -> String {
    std::fs::read_to_string(common::root().join("cases/rayleigh-free-field.toml"))
        .unwrap()
        .replace("end_s = 0.21 ", "end_s = 0.05 ")
        + "\n[numerics]\nbubble_segments = 8\n[output]\nvtk_interval = 1\nrevolve_segments = 4\n"
}

/// `bubblefsi run` of the tiny case with the fault `fault` (`FLUID_BEM_TEST_FAULT`), the fluid
/// where `fluid` says: exit status, stderr, the run directory's summary.json.
fn run_with_fault(
    tmp: &TempDir,
    name: &str,
    fault: &str,
    fluid: &str,
) -> (Option<i32>, String, serde_json::Value) {
    let case = tmp.write(&format!("{name}.toml"), &tiny_case());
    let out = tmp.path().join(name);
    let mut child = bubblefsi_command()
        .arg("run")
        .arg(&case)
        .args(["--quiet", "--fluid", fluid, "--out"])
        .arg(&out)
        .env("FLUID_BEM_TEST_FAULT", fault)
        .env_remove("BUBBLEFSI_LOG")
        .env_remove("RUST_BACKTRACE")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || std::io::read_to_string(err).unwrap_or_default());
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("the run did not end within 60 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let stderr = reader.join().unwrap();
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    (
        status.code(),
        stderr,
        serde_json::from_str(&summary).unwrap(),
    )
}

/// A NaN kinetic energy at step 5 (fluid process) and an infinite volume at step 3 (fluid in
/// the coordinator's process): each run stops at that step, exit status 1, naming the column
/// and the step on stderr's last line, in summary.json (failed, stage run) and run.log's last
/// line; history.csv holds the steps before it and nothing of it; no output holds a NaN or an
/// inf (the scan, at the TempDir's drop and here).
#[test]
fn a_run_whose_state_goes_non_finite_stops_at_that_step_naming_the_quantity() {
    if !cfg!(debug_assertions) {
        // the hook exists only with debug assertions (the test profile keeps them)
        println!("skipped: a build without debug assertions has no fault injection");
        return;
    }
    let tmp = TempDir::new("nan-guard", "e2e");
    for (name, fault, fluid, value, column, step) in [
        (
            "nan",
            "nan:kinetic_energy:5",
            "process",
            "NaN",
            "kinetic_energy_j",
            5,
        ),
        ("inf", "inf:volume:3", "in-process", "inf", "volume_m3", 3),
    ] {
        let (code, stderr, summary) = run_with_fault(&tmp, name, fault, fluid);
        let last = stderr.lines().last().unwrap_or("");
        println!("{fault}: {last}");
        let named = format!("non-finite value {value} of {column} at step {step} ");
        assert_eq!(code, Some(1), "{stderr}");
        assert!(
            last.starts_with("error: ") && last.contains(&named),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(summary["status"], "failed", "{summary}");
        assert_eq!(summary["stage"], "run", "{summary}");
        assert!(
            summary["error"]
                .as_str()
                .is_some_and(|e| e.contains(&named)),
            "{summary}"
        );
        let out = tmp.path().join(name);
        let log = std::fs::read_to_string(out.join("run.log")).unwrap();
        let log_last = log.lines().last().unwrap_or("");
        assert!(
            log_last.contains("failed at stage run") && log_last.contains(&named),
            "{log_last}"
        );
        let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
        let steps: Vec<&str> = history
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap())
            .collect();
        let expected: Vec<String> = (0..step).map(|s| s.to_string()).collect();
        assert_eq!(steps, expected, "{history}");
        let found = common::non_finite_in_outputs(&out);
        assert!(found.is_empty(), "{found:?}");
        // the scan looked at real outputs: the surfaces of the steps before
        assert!(out.join("bubble_000001.vtp").exists());
    }
}

/// The scan finds a non-finite number where an output holds one, with its line and column, in
/// CSV fields, JSON and TOML values, VTK arrays and SVG attributes, and nothing in text that
/// merely names one (an error message in summary.json, a CSV message field, a word), nor in
/// the case files a test writes (inputs, not outputs).
#[test]
fn the_output_scan_names_file_line_and_column_of_each_nan_and_inf() {
    let csv = "step,volume_m3,message\n0,1.5,ok\n1,NaN,the value NaN of volume\n2,-inf,x\n";
    assert_eq!(
        non_finite_in_text("history.csv", csv),
        vec![(3, 3, "NaN".into()), (4, 3, "-inf".into())]
    );
    let json = "{\n  \"error\": \"non-finite value NaN of x\",\n  \"v\": NaN,\n  \"w\": 1e999\n}";
    assert_eq!(
        non_finite_in_text("summary.json", json),
        vec![(3, 8, "NaN".into()), (4, 8, "1e999".into())]
    );
    let vtp = "<DataArray Name=\"phi\">\n 1e-3 0 nan 2.5e1\n</DataArray>";
    assert_eq!(non_finite_in_text("b.vtp", vtp), vec![(2, 9, "nan".into())]);
    let svg = "<path d=\"M 1 2 L inf 3\"/> <text>information</text>";
    assert_eq!(
        non_finite_in_text("f.svg", svg),
        vec![(1, 18, "inf".into())]
    );
    // a key that ends in a word that reads as a number is not one (`rho_inf`)
    let toml = "name = \"nan\"\nmax = inf\ngeneralized_alpha_rho_inf = 0.8\n";
    assert_eq!(
        non_finite_in_text("case.resolved.toml", toml),
        vec![(2, 7, "inf".into())]
    );
    let tmp = TempDir::new("nan-guard", "scan");
    tmp.write("case.toml", "initial_radius_m = nan\n");
    assert!(common::non_finite_in_outputs(tmp.path()).is_empty());
    std::fs::create_dir_all(tmp.path().join("run")).unwrap();
    tmp.write("run/history.csv", csv);
    let found = common::non_finite_in_outputs(tmp.path());
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[0].ends_with("run/history.csv:3:3: NaN"), "{found:?}");
    // the TempDir's drop would fail the test on these: clear them first
    std::fs::remove_dir_all(tmp.path().join("run")).unwrap();
}
