//! The flow speed against the liquid's speed of sound (`[liquid] sound_speed_m_s`, water's
//! 1480 m/s by default): `check` estimates the peak wall speed from the strength (the
//! Rayleigh-Plesset energy balance) and `run` records the run's own (summary.json's
//! `bubble.max_wall_speed_m_s`); either warns above Mach 0.1, where the compressible
//! corrections (first order in Mach) reach ~10 % (`coordinator::case::mach`). A warning: the
//! case still checks (exit status 0) and runs.

use crate::common::{bubblefsi_in, root, TempDir};

/// The free-field case (P_g0 / P_o = 100: a peak wall speed ~46 m/s), with `liquid` lines
/// added to its `[liquid]` table, small and short (the peak is early in the growth).
fn free_field(liquid: &str, gas_pressure: &str) -> String {
    std::fs::read_to_string(root().join("cases/rayleigh-free-field.toml"))
        .unwrap()
        .replacen("[liquid]\n", &format!("[liquid]\n{liquid}\n"), 1)
        .replacen("sound_speed_m_s = 1480.0", "", 1)
        .replacen(
            "initial_gas_pressure_pa = 1.0e7",
            &format!("initial_gas_pressure_pa = {gas_pressure}"),
            1,
        )
        .replacen("end_s = 0.21 ", "end_s = 0.05 ", 1)
        + "\n[numerics]\nbubble_segments = 8\n[output]\nvtk_interval = 0\n"
}

/// The Mach number `check` prints.
fn mach_of(check: &str) -> f64 {
    let line = check
        .lines()
        .find(|l| l.starts_with("flow speed: "))
        .unwrap_or_else(|| panic!("no flow speed line: {check}"));
    line.rsplit("Mach ").next().unwrap().trim().parse().unwrap()
}

/// `check`: the seed case (46 m/s in water, Mach 0.031) passes without a warning; ten times
/// the gas pressure (Mach 0.1 and more), or the same bubble in a bubbly liquid whose sound
/// speed is 100 m/s, is warned about, naming the speed, the Mach number and the sound speed;
/// still valid (exit status 0). A sound speed of 0 is refused naming the key.
#[test]
fn check_warns_when_the_estimated_wall_speed_passes_mach_0_1() {
    let tmp = TempDir::new("sound-speed", "check");
    let check = |name: &str, text: &str| {
        let case = tmp.write(name, text);
        let out = bubblefsi_in(tmp.path(), &["check".as_ref(), case.as_os_str()]);
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, water, _) = check("water.toml", &free_field("", "1.0e7"));
    assert_eq!(code, Some(0));
    let m = mach_of(&water);
    assert!((0.025..0.035).contains(&m), "{water}");
    assert!(!water.contains("warning"), "{water}");
    let (code, strong, _) = check("strong.toml", &free_field("", "1.0e9"));
    assert_eq!(code, Some(0), "{strong}");
    assert!(mach_of(&strong) > 0.1, "{strong}");
    let warning = strong.lines().find(|l| l.starts_with("warning: ")).unwrap();
    assert!(
        warning.contains("above Mach 0.1") && warning.contains("sound speed 1480 m/s"),
        "{warning}"
    );
    let (code, bubbly, _) = check(
        "bubbly.toml",
        &free_field("sound_speed_m_s = 100.0", "1.0e7"),
    );
    assert_eq!(code, Some(0));
    assert!((m * 14.8 - mach_of(&bubbly)).abs() < 0.01, "{bubbly}");
    assert!(bubbly.contains("sound speed 100 m/s"), "{bubbly}");
    let (code, _, err) = check("zero.toml", &free_field("sound_speed_m_s = 0.0", "1.0e7"));
    assert_eq!(code, Some(2));
    assert!(
        err.contains("liquid.sound_speed_m_s: must be a positive number"),
        "{err}"
    );
}

/// `run`: the free-field bubble's peak wall speed, measured (summary.json's
/// `bubble.max_wall_speed_m_s`), is the energy balance's estimate to a few per cent; in a
/// liquid whose sound speed is 100 m/s that is Mach 0.46: run.log and summary.json's
/// `warnings` say so, and the run completes. In water, no warning.
#[test]
fn run_warns_when_the_peak_wall_speed_passes_mach_0_1() {
    let tmp = TempDir::new("sound-speed", "run");
    for (name, liquid, warns) in [
        ("bubbly", "sound_speed_m_s = 100.0", true),
        ("water", "", false),
    ] {
        let case = tmp.write(&format!("{name}.toml"), &free_field(liquid, "1.0e7"));
        let out_dir = tmp.path().join(name);
        let out = bubblefsi_in(
            tmp.path(),
            &[
                "run".as_ref(),
                case.as_os_str(),
                "--quiet".as_ref(),
                "--fluid".as_ref(),
                "in-process".as_ref(),
                "--out".as_ref(),
                out_dir.as_os_str(),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
                .unwrap();
        let measured = summary["bubble"]["max_wall_speed_m_s"].as_f64().unwrap();
        // the estimate for P_g0 / P_o = 100, k = 1.25, R0 = 0.1485 R_max, sqrt(P_o / rho) = 10 m/s
        let estimate =
            10.0 * coordinator::case::mach::peak_wall_speed(0.1485, 100.0, 1.25, 0.0, 0.0);
        println!("{name}: measured {measured} m/s, estimated {estimate} m/s");
        assert!(
            (measured / estimate - 1.0).abs() < 0.05,
            "{measured} {estimate}"
        );
        let log = std::fs::read_to_string(out_dir.join("run.log")).unwrap();
        let warnings = summary["warnings"].as_array();
        if warns {
            let w = warnings
                .and_then(|w| w.first())
                .and_then(|w| w.as_str())
                .unwrap();
            assert!(
                w.contains("peak wall speed")
                    && w.contains("above Mach 0.1")
                    && w.contains("sound speed 100 m/s"),
                "{w}"
            );
            assert!(log.contains(w), "{log}");
        } else {
            assert!(warnings.is_none(), "{summary}");
            assert!(!log.contains("Mach"), "{log}");
        }
    }
}
