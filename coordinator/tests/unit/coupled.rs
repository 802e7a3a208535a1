//! Coupled runs from the command line: the seed paper's rigidly moving sphere with the rigid
//! body in the fluid process and in the `struct-fe` process, and a structure process killed
//! mid-run.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common;

use crate::common::{root, shm_entries_of};

fn temp(name: &str) -> PathBuf {
    common::temp("coupled", name)
}

fn ensure_struct_fe() {
    common::built("struct-fe", "struct-fe");
}

/// `bubblefsi run CASE --quiet ARGS --out OUT`, run from `cwd`.
fn bubblefsi_run(case: &Path, args: &[&str], out: &Path, cwd: &Path) -> Command {
    let mut c = common::bubblefsi_command();
    c.arg("run")
        .arg(case)
        .arg("--quiet")
        .args(args)
        .arg("--out")
        .arg(out)
        .current_dir(cwd);
    c
}

fn history(dir: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// Waits until `child` (a `bubblefsi run`) has started its struct-fe process and begun its
/// history in `run_dir`; returns the structure's pid.
fn wait_for_structure(child: &std::process::Child, run_dir: &Path) -> String {
    wait_for_child(child, run_dir, "struct-fe")
}

/// Waits until `child` (a `bubblefsi run`) has started a process named `name` and begun its
/// history in `run_dir`; returns that process's pid.
fn wait_for_child(child: &std::process::Child, run_dir: &Path, name: &str) -> String {
    let started = Instant::now();
    loop {
        let out = Command::new("pgrep")
            .args(["-P", &child.id().to_string(), name])
            .output()
            .unwrap();
        let pids = String::from_utf8_lossy(&out.stdout).trim().to_string();
        if !pids.is_empty() && run_dir.join("history.csv").exists() {
            return pids.lines().next().unwrap().to_string();
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the {name} process did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Waits until the run in `run_dir` has written `rows` rows of its history (the run is under
/// way: a fault injected before the first rows would test the start-up, whose timing depends
/// on the machine's load).
fn wait_for_history_rows(run_dir: &Path, rows: usize) {
    let started = Instant::now();
    while std::fs::read_to_string(run_dir.join("history.csv")).map_or(0, |t| t.lines().count())
        < rows + 1
    {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the run wrote no {rows} history rows within 60 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// What a stopped run under `dir/run` must leave: its structure process (pid
/// `structure_pid`) gone, a `summary.json` saying "failed" (returned), the history written so
/// far readable, and nothing of its iceoryx2 domain (`run_prefix`) in /dev/shm.
fn stopped_cleanly(dir: &Path, structure_pid: &str, run_prefix: &str) -> serde_json::Value {
    let alive = Command::new("kill")
        .args(["-0", structure_pid])
        .stderr(Stdio::null())
        .status()
        .unwrap()
        .success();
    assert!(!alive, "struct-fe (pid {structure_pid}) is still running");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["status"], "failed");
    assert!(!history(&dir.join("run")).is_empty());
    let after = shm_entries_of(run_prefix);
    assert!(after.is_empty(), "left in /dev/shm: {after:?}");
    summary
}

/// The three-process run (coordinator, `fluid-bem`, `struct-fe`), the fluid in the coordinator with
/// the structure in `struct-fe`, and everything in one process write the same history.csv, byte for
/// byte.
#[test]
fn moving_sphere_in_one_two_and_three_processes_agree_bitwise() {
    ensure_struct_fe();
    let dir = temp("moving");
    let case = dir.join("case.toml");
    // the first 40 % of the case keeps the test short: growth to past the maximum
    let text = std::fs::read_to_string(root().join("cases/sphere-1.5-moving.toml"))
        .unwrap()
        .replace("end_s = 0.0365", "end_s = 0.015");
    std::fs::write(&case, text).unwrap();
    let mut prefixes = Vec::new();
    let modes: [(&str, &[&str]); 3] = [
        ("in-process", &["--structure", "in-process"]),
        ("fluid-in-process", &["--fluid", "in-process"]),
        ("process", &[]),
    ];
    for (name, args) in modes {
        let child = bubblefsi_run(&case, args, &dir.join(name), &dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        prefixes.push(format!("bfsi{}x", child.id()));
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let text = |name: &str| std::fs::read_to_string(dir.join(name).join("history.csv")).unwrap();
    assert!(
        text("in-process") == text("process"),
        "three processes and one differ"
    );
    assert!(
        text("fluid-in-process") == text("process"),
        "two processes and three differ"
    );
    assert!(dir.join("process/fluid.toml").exists());
    let rows = history(&dir.join("process"));
    assert!(rows.len() > 20, "{} steps", rows.len());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("process/summary.json")).unwrap())
            .unwrap();
    assert!(summary["run"]["coupling_iterations"].as_f64().unwrap() >= 1.0);
    // the wall time split between fluid, structure and exchange
    let run = &summary["run"];
    let get = |k: &str| {
        run[k]
            .as_f64()
            .unwrap_or_else(|| panic!("run.{k} in summary.json"))
    };
    let (wall, fluid, structure, exchange, round_trip) = (
        get("wall_s"),
        get("fluid_s"),
        get("structure_s"),
        get("exchange_s"),
        get("structure_round_trip_s"),
    );
    println!("wall {wall:.3} s: fluid {fluid:.3}, structure {structure:.4}, exchange {exchange:.4} (round trips {round_trip:.4})");
    assert!(structure > 0.0 && exchange > 0.0 && fluid > 0.0);
    assert!((structure + exchange - round_trip).abs() <= 1e-9 * round_trip.max(1.0));
    assert!((fluid + round_trip - wall).abs() <= 1e-9 * wall);
    assert!(
        std::fs::read_to_string(dir.join("process/structure-sphere.toml"))
            .unwrap()
            .contains("kind = \"rigid\"")
    );
    let left: Vec<String> = prefixes.iter().flat_map(|p| shm_entries_of(p)).collect();
    assert!(left.is_empty(), "left in /dev/shm: {left:?}");
    crate::common::remove_outputs(&dir);
}

#[test]
fn killing_the_structure_process_stops_the_run_with_a_clear_error() {
    ensure_struct_fe();
    let dir = temp("kill");
    let mut child = bubblefsi_run(
        Path::new("cases/sphere-1.5-moving.toml"),
        &["--structure", "process"],
        &dir.join("run"),
        &root(),
    )
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    // wait for the structure process to serve and the run to be under way, then kill it
    let structure_pid = wait_for_structure(&child, &dir.join("run"));
    wait_for_history_rows(&dir.join("run"), 1);
    let (status, elapsed, stderr) = signal_and_wait(&mut child, "-9", &structure_pid);
    assert!(!status.success());
    assert!(elapsed < Duration::from_secs(2), "{elapsed:?}");
    assert!(
        stderr.contains("structure") && stderr.contains("struct-fe"),
        "{stderr}"
    );
    // what was written stays readable
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["status"], "failed");
    assert!(!history(&dir.join("run")).is_empty());
    crate::common::remove_outputs(&dir);
}

/// Sends `signal` (a `kill` flag) to process `pid` and waits, at most 10 s, for the
/// coordinator `child` to end: its exit status, the time it took after the signal, and its
/// stderr.
fn signal_and_wait(
    child: &mut std::process::Child,
    signal: &str,
    pid: &str,
) -> (std::process::ExitStatus, Duration, String) {
    Command::new("kill").args([signal, pid]).status().unwrap();
    let sent = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            sent.elapsed() < Duration::from_secs(10),
            "bubblefsi did not stop after kill {signal} {pid}"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let elapsed = sent.elapsed();
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    println!(
        "stopped {elapsed:?} after kill {signal}: {}",
        stderr.lines().last().unwrap_or("")
    );
    (status, elapsed, stderr)
}

fn short_moving_case(dir: &Path, end_s: f64) -> PathBuf {
    let case = dir.join("case.toml");
    let text = std::fs::read_to_string(root().join("cases/sphere-1.5-moving.toml"))
        .unwrap()
        .replace("end_s = 0.0365", &format!("end_s = {end_s}"));
    std::fs::write(&case, text).unwrap();
    case
}

/// Two coupled runs at the same time on the machine do not interfere (each has its own
/// iceoryx2 prefix and service names): both complete, with identical histories.
#[test]
fn two_coupled_runs_at_the_same_time_do_not_interfere() {
    ensure_struct_fe();
    let dir = temp("parallel");
    let case = short_moving_case(&dir, 0.008);
    let spawn = |name: &str| {
        bubblefsi_run(&case, &["--structure", "process"], &dir.join(name), &dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn("a"), spawn("b"));
    for (name, child) in [("a", a), ("b", b)] {
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "run {name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (ha, hb) = (history(&dir.join("a")), history(&dir.join("b")));
    assert!(ha.len() > 10);
    assert_eq!(ha, hb);
    crate::common::remove_outputs(&dir);
}

/// Ctrl-C (SIGINT) stops the coordinator and its structure process cleanly, the outputs
/// written so far stay readable, and nothing of the run stays in /dev/shm.
#[test]
fn sigint_stops_the_run_and_the_structure_cleanly() {
    ensure_struct_fe();
    let dir = temp("sigint");
    let case = short_moving_case(&dir, 0.0365);
    let mut child = bubblefsi_run(&case, &["--structure", "process"], &dir.join("run"), &dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the run's iceoryx2 prefixes start with "bfsi<coordinator pid>x" (other tests running at
    // the same time have their own)
    let run_prefix = format!("bfsi{}x", child.id());
    let structure_pid = wait_for_structure(&child, &dir.join("run"));
    wait_for_history_rows(&dir.join("run"), 1);
    let coordinator_pid = child.id().to_string();
    let (status, _, stderr) = signal_and_wait(&mut child, "-INT", &coordinator_pid);
    assert!(!status.success());
    assert!(stderr.contains("interrupted"), "{stderr}");
    stopped_cleanly(&dir, &structure_pid, &run_prefix);
    crate::common::remove_outputs(&dir);
}

/// A structure written in Python: the moving sphere with the structure written from
/// docs/PROTOCOL.md (`protocol/examples/python/mass_spring_structure.py`, no spring, the body's
/// weight) agrees with struct-fe's rigid body: every history column within 1e-8 of its own
/// largest magnitude (coupling tolerance 1e-12, so that the two structures' different rounding
/// cannot change the number of iterations). Fails in CI (CI set) if Python's iceoryx2 is missing.
#[test]
fn python_structure_agrees_with_struct_fe_on_the_moving_sphere() {
    let has_python = Command::new("python3")
        .args(["-c", "import iceoryx2, numpy"])
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !has_python {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs python3 with iceoryx2==0.10.0 and numpy"
        );
        println!("skipped: python3 with iceoryx2 and numpy not found");
        return;
    }
    ensure_struct_fe();
    let dir = temp("python");
    let case = short_moving_case(&dir, 0.015);
    let mut text = std::fs::read_to_string(&case).unwrap();
    text += "\n[coupling]\nrelative_tolerance = 1e-12\nabsolute_tolerance = 1e-14\n";
    std::fs::write(&case, text).unwrap();
    let peer = root().join("protocol/examples/python/mass_spring_structure.py");
    // the sphere of cases/sphere-1.5-moving.toml: 64 segments (65 nodes), radius 4 R_max
    let python = format!(
        "python3 {} --nodes=65 --radius=1.774289 --mass=82251 --stiffness=0 --gravity=9.81",
        peer.display()
    );
    for (name, args) in [
        ("struct-fe", vec!["--structure", "process"]),
        ("python", vec!["--structure-cmd", python.as_str()]),
    ] {
        let out = bubblefsi_run(&case, &args, &dir.join(name), &dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (a, b) = (
        history(&dir.join("struct-fe")),
        history(&dir.join("python")),
    );
    assert_eq!(a.len(), b.len());
    let header = std::fs::read_to_string(dir.join("struct-fe/history.csv")).unwrap();
    let names: Vec<&str> = header.lines().next().unwrap().split(',').collect();
    let mut worst: f64 = 0.0;
    for c in 0..a[0].len() {
        // the energy drift is already relative to the initial energy (and a few 1e-6 here)
        let scale = if names[c] == "energy_drift" {
            1.0
        } else {
            a.iter().map(|r| r[c].abs()).fold(0.0, f64::max)
        };
        if scale > 0.0 {
            let d = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x[c] - y[c]).abs())
                .fold(0.0, f64::max);
            worst = worst.max(d / scale);
        }
    }
    println!(
        "{} steps, largest difference {worst:e} of a column's scale",
        a.len()
    );
    assert!(worst <= 1e-8);
    crate::common::remove_outputs(&dir);
}

/// The added-mass-aware mode through the struct-fe process (`[coupling] added_mass = true`: the
/// fluid's added-mass operator goes with the pressures and struct-fe's rigid body takes it into its
/// solve) on the moving sphere. Implicit with the operator ends in the same state as IQN-ILS
/// (coupling tolerance 1e-6 relative); with one exchange per window (explicit) it stays stable and
/// close.
#[test]
fn added_mass_coupling_through_struct_fe_agrees_with_iqn_ils() {
    ensure_struct_fe();
    let dir = temp("added-mass");
    let case = short_moving_case(&dir, 0.004);
    let text = std::fs::read_to_string(&case).unwrap();
    let variant = |name: &str, coupling: &str| {
        let f = dir.join(format!("{name}.toml"));
        std::fs::write(&f, format!("{text}\n[coupling]\n{coupling}\n")).unwrap();
        f
    };
    let runs = [
        ("iqn-ils", case.clone()),
        (
            "added-mass",
            variant(
                "added-mass",
                "added_mass = true\nacceleration = \"constant\"\nrelaxation = 1.0",
            ),
        ),
        (
            "added-mass-explicit",
            variant(
                "added-mass-explicit",
                "added_mass = true\nscheme = \"explicit\"",
            ),
        ),
    ];
    for (name, file) in &runs {
        let out = bubblefsi_run(file, &["--structure", "process"], &dir.join(name), &dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let summary = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(name).join("summary.json")).unwrap())
            .unwrap()
    };
    let its = |name: &str| {
        summary(name)["run"]["coupling_iterations"]
            .as_f64()
            .unwrap()
    };
    let reference = history(&dir.join("iqn-ils"));
    let end_difference = |name: &str| {
        let h = history(&dir.join(name));
        let (ra, rb) = (reference.last().unwrap(), h.last().unwrap());
        assert_eq!(ra[0], rb[0], "{name}: both end at the case's end time");
        // physical columns only: the last step length and the energy-drift diagnostic
        // depend on the step sequence, not on the state
        let header = std::fs::read_to_string(dir.join(name).join("history.csv")).unwrap();
        let names: Vec<&str> = header.lines().next().unwrap().split(',').collect();
        let mut worst: f64 = 0.0;
        for c in 1..ra.len() {
            if matches!(names[c], "dt_s" | "energy_drift") {
                continue;
            }
            let scale = reference.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
            if scale > 0.0 {
                worst = worst.max((ra[c] - rb[c]).abs() / scale);
            }
        }
        worst
    };
    let (d_implicit, d_explicit) = (
        end_difference("added-mass"),
        end_difference("added-mass-explicit"),
    );
    println!(
        "exchanges per window: IQN-ILS {:.3}, added-mass implicit {:.3}, added-mass explicit {:.3}; end-state difference from IQN-ILS (of each column's scale): implicit {d_implicit:.2e}, explicit {d_explicit:.2e}",
        its("iqn-ils"),
        its("added-mass"),
        its("added-mass-explicit")
    );
    assert_eq!(its("added-mass-explicit"), 1.0);
    assert!(d_implicit < 1e-4);
    assert!(d_explicit < 2e-3);
    crate::common::remove_outputs(&dir);
}

/// The fluid is a process of its own (the coordinator's child beside the structure); SIGKILLed
/// mid-run, the coordinator stops within 0.5 s with a non-zero status and a message naming the
/// fluid process, the structure process is shut down, nothing of the run stays in /dev/shm, and the
/// outputs written so far stay readable.
#[test]
fn a_killed_fluid_process_stops_the_run_and_its_structure() {
    ensure_struct_fe();
    let dir = temp("kill-fluid");
    let case = short_moving_case(&dir, 0.0365);
    let mut child = bubblefsi_run(&case, &[], &dir.join("run"), &dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let run_prefix = format!("bfsi{}x", child.id());
    let structure_pid = wait_for_structure(&child, &dir.join("run"));
    let fluid_pid = wait_for_child(&child, &dir.join("run"), "fluid-bem");
    // a few steps into the run
    wait_for_history_rows(&dir.join("run"), 3);
    let (status, elapsed, stderr) = signal_and_wait(&mut child, "-9", &fluid_pid);
    assert!(!status.success());
    assert!(elapsed < Duration::from_millis(500), "{elapsed:?}");
    assert!(
        stderr.contains("fluid process") && stderr.contains(&format!("pid {fluid_pid}")),
        "{stderr}"
    );
    assert!(stderr.contains("SIGKILL"), "{stderr}");
    let summary = stopped_cleanly(&dir, &structure_pid, &run_prefix);
    assert!(summary["error"].as_str().unwrap().contains("fluid process"));
    crate::common::remove_outputs(&dir);
}

/// `--fluid-cmd` swaps the fluid program (here a wrapper script that records its arguments and
/// starts `fluid-bem`), as `--structure-cmd` swaps the structure.
#[test]
fn fluid_cmd_swaps_the_fluid_program() {
    ensure_struct_fe();
    let dir = temp("fluid-cmd");
    let case = short_moving_case(&dir, 0.004);
    let fluid_bem = common::built("fluid-bem", "fluid-bem");
    let wrapper = dir.join("my-fluid.sh");
    let record = dir.join("args.txt");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/sh\necho \"$@\" > {}\nexec {} \"$@\"\n",
            record.display(),
            fluid_bem.display()
        ),
    )
    .unwrap();
    let sh = format!("sh {}", wrapper.display());
    let out = bubblefsi_run(&case, &["--fluid-cmd", &sh], &dir.join("run"), &dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let args = std::fs::read_to_string(&record).unwrap();
    assert!(
        args.starts_with("run ") && args.contains("fluid.toml") && args.contains("--out"),
        "{args}"
    );
    assert!(history(&dir.join("run")).len() > 3);
    crate::common::remove_outputs(&dir);
}
