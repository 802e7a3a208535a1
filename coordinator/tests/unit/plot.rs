//! `bubblefsi plot`: figures (PNG and SVG) of real run directories, the comparison of two runs
//! (`comparison.csv`, `comparison.md`) and the input errors.
//!
//! The runs are short, coarse copies of `cases/sphere-1.5-fixed.toml` (a fixed body: no
//! structure process), through the first collapse so that every table column has a value.

use crate::common::{bubblefsi_in, Table, TempDir};
use std::path::Path;

const CASE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../cases/sphere-1.5-fixed.toml"
);

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The fixed-sphere case, coarse (16 bubble segments, 32 on the sphere), with the bubble
/// `centre_z` above the sphere's centre, named `name`, to `end_s`.
fn coarse_case(name: &str, centre_z: f64, end_s: f64) -> String {
    let text = std::fs::read_to_string(CASE).expect("the case is readable");
    let mut out = String::new();
    for line in text.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        out += &match key {
            "name" if line.contains("sphere-1.5-fixed") => format!("name = \"{name}\""),
            "center_m" if line.contains("2.439647") => format!("center_m = [0.0, 0.0, {centre_z}]"),
            "segments" => "segments = 32".to_string(),
            "end_s" => format!("end_s = {end_s}"),
            _ => line.to_string(),
        };
        out.push('\n');
    }
    out + "\n[numerics]\nbubble_segments = 16\ntolerance = 1e-5\n\n[output]\nvtk_interval = 5\nrevolve_segments = 0\n"
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 1000,
        "{}: {} bytes",
        path.display(),
        bytes.len()
    );
}

fn assert_svg(path: &Path) {
    let svg = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let start = svg.trim_start();
    assert!(
        start.starts_with("<svg") || start.starts_with("<?xml"),
        "{}: {}",
        path.display(),
        &svg[..svg.len().min(100)]
    );
    assert!(svg.trim_end().ends_with("</svg>"), "{}", path.display());
}

#[test]
fn run_plot_and_compare_two_runs() {
    let tmp = TempDir::new("plot", "runs");
    let mut dirs = Vec::new();
    for (name, z, end) in [("near", 2.439647, 0.0365), ("far", 2.6, 0.038)] {
        let case = tmp.0.join(format!("{name}.toml"));
        std::fs::write(&case, coarse_case(name, z, end)).unwrap();
        let dir = tmp.0.join(name);
        let out = bubblefsi_in(
            &tmp.0,
            &[
                "run",
                case.to_str().unwrap(),
                "--quiet",
                "--out",
                dir.to_str().unwrap(),
            ],
        );
        assert!(out.status.success(), "{}", text(&out.stderr));
        // the end of the run wrote the figures (today's SVG names and their PNGs)
        for stem in ["radius", "poles", "energy", "pressure", "contours"] {
            assert_svg(&dir.join(format!("{stem}.svg")));
            assert_png(&dir.join(format!("{stem}.png")));
        }
        let contours = std::fs::read_to_string(dir.join("contours.csv")).unwrap();
        assert!(contours.starts_with("step,t_s,surface,node,r_m,z_m\n"));
        assert!(contours.contains(",bubble,0,") && contours.contains(",sphere,0,"));
        dirs.push(dir);
    }

    // one run: its figures again, nothing else
    std::fs::remove_file(dirs[0].join("contours.png")).unwrap();
    let out = bubblefsi_in(
        &tmp.0,
        &["plot", dirs[0].to_str().unwrap(), "--exaggeration", "25"],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_png(&dirs[0].join("contours.png"));
    assert!(text(&out.stdout).contains("contours.png"));
    assert!(!tmp.0.join("results").exists(), "one run: no comparison");

    // two runs: comparison in the default directory results/compare (relative to the cwd)
    let out = bubblefsi_in(
        &tmp.0,
        &["plot", dirs[0].to_str().unwrap(), dirs[1].to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let cmp = tmp.0.join("results/compare");
    for stem in ["compare_pressure", "compare_radius", "compare_poles"] {
        assert_svg(&cmp.join(format!("{stem}.svg")));
        assert_png(&cmp.join(format!("{stem}.png")));
    }
    let table = Table::read(&cmp.join("comparison.csv"));
    let header = &table.header;
    assert_eq!(
        table.rows.len(),
        2,
        "a header and one line per run: {:?}",
        table.rows
    );
    for col in [
        "run",
        "case",
        "run_dir",
        "peak_sphere-top_pa",
        "time_of_peak_sphere-top_s",
        "period_s",
        "r_max_m",
        "rel_peak_sphere-top",
        "rel_period",
        "rel_r_max",
    ] {
        assert!(header.iter().any(|h| h == col), "{col} not in {header:?}");
    }
    for (i, case) in ["near", "far"].into_iter().enumerate() {
        let row = &table.rows[i];
        assert_eq!(row.len(), header.len(), "{row:?}");
        assert_eq!(row[1], case);
        for h in &header[3..] {
            table.num(i, h); // a finite number
        }
    }
    assert_eq!(
        table.num(0, "rel_period"),
        0.0,
        "the first run is the reference"
    );
    assert!(table.num(0, "peak_sphere-top_pa") > 1e6);
    assert!((table.num(0, "r_max_m") - 0.4436).abs() < 0.01);
    assert!(
        table.num(1, "rel_peak_sphere-top") < 0.0,
        "farther away, a lower peak"
    );
    // the peak overpressure: the peak less the hydrostatic pressure at the sphere's top,
    // P_o + rho g (z_bubble - 1.774289 m)
    for (i, z_bubble) in [2.439647, 2.6].into_iter().enumerate() {
        let hydrostatic = 923016.0 + 1000.0 * 9.81 * (z_bubble - 1.774289);
        let d =
            table.num(i, "peak_sphere-top_pa") - table.num(i, "peak_overpressure_sphere-top_pa");
        assert!(
            (d / hydrostatic - 1.0).abs() < 1e-9,
            "run {i}: {d} against {hydrostatic}"
        );
    }
    assert!(table.num(1, "rel_peak_overpressure_sphere-top") < table.num(1, "rel_peak_sphere-top"));
    let md = std::fs::read_to_string(cmp.join("comparison.md")).unwrap();
    assert!(
        md.contains("| near | near |") && md.contains("| far | far |"),
        "{md}"
    );

    // --out
    let other = tmp.0.join("elsewhere");
    let out = bubblefsi_in(
        &tmp.0,
        &[
            "plot",
            dirs[0].to_str().unwrap(),
            dirs[1].to_str().unwrap(),
            "--out",
            other.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(other.join("comparison.csv").is_file());

    // a run that stopped mid-way: a partial last line, no summary: still plotted
    let partial = tmp.0.join("partial");
    std::fs::create_dir_all(&partial).unwrap();
    let history = std::fs::read_to_string(dirs[0].join("history.csv")).unwrap();
    let half: String = history.lines().take(40).collect::<Vec<_>>().join("\n");
    std::fs::write(partial.join("history.csv"), format!("{half}\n12,0.01")).unwrap();
    let contours = std::fs::read_to_string(dirs[0].join("contours.csv")).unwrap();
    let part: String = contours.lines().take(300).collect::<Vec<_>>().join("\n");
    std::fs::write(partial.join("contours.csv"), part).unwrap();
    let out = bubblefsi_in(
        &tmp.0,
        &["plot", partial.to_str().unwrap(), dirs[0].to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_png(&partial.join("contours.png"));
    assert_png(&partial.join("pressure.png"));
}

#[test]
fn missing_run_directory_is_exit_2_naming_it() {
    let tmp = TempDir::new("plot", "missing");
    let out = bubblefsi_in(&tmp.0, &["plot", "no-such-run"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("no-such-run"), "{err}");
    assert!(!err.contains("panicked"), "{err}");

    // a directory without history.csv
    let empty = tmp.0.join("empty-run");
    std::fs::create_dir_all(&empty).unwrap();
    let out = bubblefsi_in(&tmp.0, &["plot", empty.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("empty-run") && err.contains("history.csv"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");

    let out = bubblefsi_in(&tmp.0, &["plot"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "clap: a run directory is required"
    );
}
