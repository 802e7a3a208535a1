//! The seed paper's deforming plate, `cases/plate-flexible.toml` run as `bubblefsi run --structure
//! in-process` runs it (the BEM liquid, struct-fe's clamped plate built from the case's structure
//! file, implicit coupling with the added-mass operator, no Rayleigh damping):
//!
//! - it runs undamped to jet touchdown;
//! - the total energy of liquid, gas and plate drifts by less than 0.5 % of the initial energy
//!   up to touchdown;
//! - the plate's trend (the paper's Figure 3b): the plate's centre and the point at half the
//!   flexible radius are first pushed away from the growing bubble, and turn toward it near the
//!   bubble's maximum size (above 90 % of the largest volume); the centre's displacement in the
//!   collapse is largest at touchdown. The paper then finds the plate pushed away again during the
//!   collapse, its largest displacement at touchdown away from the bubble; this plate (97 lbm/ft^2
//!   over R_max / 32: about ten times steel's density, its wet period about five bubble periods) is
//!   drawn toward the collapsing bubble up to touchdown instead, because its displacement follows
//!   the time integral of the impulse of the liquid's pressure, not the pressure itself
//!   (cases/README.md, "The deforming plate against the seed paper"). The test states what the
//!   model gives, so that a change in it is seen.
//!
//! And `cases/plate-steel-damped.toml`, the paper's 97 lbm/ft^2 read as steel (60.3 mm thick,
//! its wet period about 2 ms, an eighth of the time to touchdown) with its ringing damped:
//! that plate follows the pressure, not its impulse, and gives all three phases of Figure 3b,
//! so the third phase is a matter of the plate's parameters, not of the coupled model; the
//! load it feels shows why the paper's plate must swing to be pushed away again (the collapse
//! hardly pushes). And `cases/plate-steel-resonant.toml`, a 14 mm steel plate whose first wet
//! mode rings at the bubble's period: undamped, the whole of Figure 3b, its largest
//! displacement away from the bubble at touchdown.

use bubblefsi_tests::{case_text, run_in_process, NodeTracks};
use coordinator::case::resolve_str;
use coordinator::io::figures::{displacement_events, DisplacementEvent};
use fluid_bem::driver::{Observer, ObserverError, Stop};
use fluid_bem::dynamics::{Diagnostics, Event, Simulation};
use fluid_bem::scene::ProbeLocation;
use std::f64::consts::PI;

const CASE: &str = "plate-flexible.toml";

/// Tracks of the probes' nodes of `resolved` (the plate's centre and r = R_f / 2).
fn probe_tracks(resolved: &coordinator::case::Resolved, case: &str) -> NodeTracks {
    let names: Vec<String> = resolved
        .scene
        .probes
        .iter()
        .map(|p| p.name.clone())
        .collect();
    assert_eq!(names, ["plate-centre", "plate-half"], "{case}");
    let nodes: Vec<(usize, usize)> = resolved
        .scene
        .probes
        .iter()
        .map(|p| match p.location {
            ProbeLocation::BodyNode { body, node } => (body, node),
            ProbeLocation::Liquid { .. } => panic!("{case}: probes on the plate"),
        })
        .collect();
    NodeTracks::new(nodes)
}

/// The turning points of track `k` (`displacement_events`), printed in ms and mm.
fn turning_points(
    rec: &NodeTracks,
    k: usize,
    name: &str,
    time_s: f64,
    length_m: f64,
) -> Vec<DisplacementEvent> {
    let events = displacement_events(&rec.t, &rec.uz[k], &rec.volume);
    for e in &events {
        println!(
            "{name}: {} at {:.3} ms, uz = {:+.4} mm, then {:+}, V / V_max = {:.3}",
            e.event,
            e.t_s * time_s * 1e3,
            e.uz_m * length_m * 1e3,
            e.then,
            e.volume_fraction
        );
    }
    events
}

#[test]
fn undamped_plate_runs_to_touchdown_keeps_energy_and_follows_the_bubble() {
    let resolved = resolve_str(&case_text(CASE)).unwrap();
    let names = ["plate-centre", "plate-half"];
    let mut rec = probe_tracks(&resolved, CASE);
    let fe = &resolved.case.bodies[0].structure.as_ref().unwrap();
    assert_eq!(fe.rayleigh_alpha_per_s.unwrap_or(0.0), 0.0);
    assert_eq!(fe.rayleigh_beta_s.unwrap_or(0.0), 0.0);
    let (time_s, length_m) = (resolved.scales.time_s, resolved.scales.length_m);
    let report = run_in_process(resolved, "plate-flexible", &mut rec);
    // touchdown, undamped
    let Ok(Stop::Event(Event::JetImpact { time, .. })) = report.outcome else {
        panic!("expected jet touchdown, got {:?}", report.outcome)
    };
    let s = &report.summary;
    println!(
        "touchdown at {:.3} ms after {} windows, {:.2} coupling iterations per window; energy drift {:.2e}",
        time * time_s * 1e3,
        s.run.steps,
        s.run.coupling_iterations.unwrap_or(0.0),
        s.energy.max_relative_drift
    );
    assert!(
        s.energy.max_relative_drift.abs() < 5e-3,
        "{}",
        s.energy.max_relative_drift
    );

    for (k, name) in names.iter().enumerate() {
        let events = turning_points(&rec, k, name, time_s, length_m);
        // the plate is above the bubble: up (+1) is away from it
        assert_eq!(events[0].then, 1, "{name}: first pushed away");
        let turn = events
            .iter()
            .find(|e| e.event == "turn")
            .unwrap_or_else(|| panic!("{name}: never turns toward the bubble"));
        assert_eq!(turn.then, -1, "{name}");
        assert!(
            turn.volume_fraction > 0.9,
            "{name}: turns toward the bubble at V / V_max = {}",
            turn.volume_fraction
        );
    }
    // the centre: after its turn, its largest displacement toward the bubble is at touchdown
    let centre = &rec.uz[0];
    let lowest = centre.iter().cloned().fold(f64::MAX, f64::min);
    assert_eq!(lowest, *centre.last().unwrap());
    assert!(lowest < 0.0);
}

/// Passes every step on to the node tracks and keeps the load across the flexible plate,
/// bottom face minus top face (nondimensional, P_o), at the top face's nodes out to the
/// flexible radius: at every step (`history`) and at the step of the bubble's largest volume
/// (`load`, the first, if several).
struct LoadAtMaximum<'a> {
    tracks: &'a mut NodeTracks,
    /// (top-face node, bottom-face node at the same radius), from the axis out.
    pairs: Vec<(usize, usize)>,
    largest_volume: f64,
    load: Vec<f64>,
    history: Vec<Vec<f64>>,
}

impl Observer for LoadAtMaximum<'_> {
    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        let p = &sim.pressures().ok_or("no body pressures")?.bodies[0];
        let load: Vec<f64> = self.pairs.iter().map(|&(t, b)| p[b] - p[t]).collect();
        if d.volume > self.largest_volume {
            self.largest_volume = d.volume;
            self.load = load.clone();
        }
        self.history.push(load);
        self.tracks.on_step(sim, d)
    }
}

/// The time integral of the positive part of `q(t)` (trapezoidal, between successive samples;
/// `q` nondimensional, `t` nondimensional) over the samples `range`.
fn positive_impulse(t: &[f64], q: &[f64], range: std::ops::Range<usize>) -> f64 {
    range
        .skip(1)
        .map(|i| 0.5 * (q[i].max(0.0) + q[i - 1].max(0.0)) * (t[i] - t[i - 1]))
        .sum()
}

/// Centre deflection (m, up) of a clamped circular plate (radius `a`, thickness `h`, E, nu)
/// under the axisymmetric load `q(r)` (Pa, up) given at the radii `r` (from 0 to a),
/// piecewise linear: Kirchhoff's bending plus Mindlin's shear deflection (shear factor 5/6),
/// by reciprocity the integral of q against the deflection under a unit load at the centre,
/// (2 r^2 ln(r/a) + a^2 - r^2) / (16 pi D) - ln(r/a) / (2 pi kappa G h) (Timoshenko &
/// Woinowsky-Krieger, section 19; uniform q gives q a^4 / (64 D) + q a^2 / (4 kappa G h)).
fn static_centre_deflection(r: &[f64], q: &[f64], a: f64, h: f64, e: f64, nu: f64) -> f64 {
    let d = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    let kappa_g_h = 5.0 / 6.0 * e / (2.0 * (1.0 + nu)) * h;
    let green = |rho: f64| {
        let ln = if rho > 0.0 { (rho / a).ln() } else { 0.0 };
        (2.0 * rho * rho * ln + a * a - rho * rho) / (16.0 * PI * d) - ln / (2.0 * PI * kappa_g_h)
    };
    // Gauss-Legendre (4 points, on [0, 1]) on each interval of the piecewise linear load
    let rule = fluid_bem::quadrature::cached_legendre(4);
    let mut w = 0.0;
    for k in 0..r.len() - 1 {
        let (r0, r1) = (r[k], r[k + 1]);
        for (&s, &wt) in rule.nodes.iter().zip(&rule.weights) {
            let rho = r0 + s * (r1 - r0);
            let load = q[k] + s * (q[k + 1] - q[k]);
            w += (r1 - r0) * wt * load * green(rho) * 2.0 * PI * rho;
        }
    }
    w
}

#[test]
fn static_centre_deflection_of_a_uniform_load_is_the_handbook_value() {
    let (a, h, e, nu, q) = (0.5, 0.05, 2.0e11, 0.3, 1.0e5);
    let r: Vec<f64> = (0..=40).map(|i| a * i as f64 / 40.0).collect();
    let w = static_centre_deflection(&r, &vec![q; r.len()], a, h, e, nu);
    let d = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    let expected = q * a.powi(4) / (64.0 * d) + q * a * a / (4.0 * 5.0 / 6.0 * e / 2.6 * h);
    approx::assert_relative_eq!(w, expected, max_relative = 1e-4);
}

/// `plate-steel-damped`: the paper's three phases, each on the plate's centre and at R_f / 2.
/// Pushed away first (the impulsive start's push, +1.06 mm at 0.67 ms at the centre, then
/// ringing that the damping takes out within a few periods); drawn toward the bubble near its
/// maximum size (about -0.09 mm at the centre wherever V / V_max >= 0.9: its quasi-static
/// response to the under-pressure, 0.55 MPa below the ambient 0.6 MPa at the centre); pushed
/// away again during the collapse (from -0.095 mm at 10.2 ms, past its rest position, to
/// +0.017 mm at touchdown, still moving away). Numbers from this machine's run of the case.
///
/// That it follows the pressure is checked against statics: at the bubble's maximum the
/// centre's deflection is within 10 % of the static deflection of the clamped plate (Kirchhoff
/// bending and Mindlin shear) under that instant's load across it, bottom face minus top face
/// (a plate following the impulse instead, as `plate-flexible`, is tens of millimetres off).
#[test]
fn steel_plate_of_the_papers_mass_follows_the_pressure_in_three_phases() {
    const STEEL: &str = "plate-steel-damped.toml";
    let resolved = resolve_str(&case_text(STEEL)).unwrap();
    let fe = &resolved.case.bodies[0].structure.as_ref().unwrap();
    assert!(fe.rayleigh_beta_s.unwrap_or(0.0) > 0.0, "{STEEL}: damped");
    let mut rec = probe_tracks(&resolved, STEEL);
    let (time_s, length_m) = (resolved.scales.time_s, resolved.scales.length_m);
    let pressure_pa = resolved.scales.pressure_pa;
    let plate = resolved.scene.bodies[0].geometry.meridian();
    let a_m = fe.flexible_radius_m.expect("flexible radius");
    // top-face nodes from the axis out to the flexible radius, and their bottom-face twins
    let n = plate.r.len();
    let pairs: Vec<(usize, usize)> = (0..n / 2)
        .take_while(|&j| plate.r[j] * length_m <= a_m * (1.0 + 1e-9))
        .map(|j| (j, n - 1 - j))
        .collect();
    for &(t, b) in &pairs {
        assert!(
            (plate.r[t] - plate.r[b]).abs() < 1e-12,
            "{STEEL}: face nodes pair up"
        );
    }
    assert!((plate.r[pairs.last().unwrap().0] * length_m / a_m - 1.0).abs() < 1e-9);
    let radii_m: Vec<f64> = pairs.iter().map(|&(t, _)| plate.r[t] * length_m).collect();
    let (h_m, e_pa, nu) = (
        resolved.case.bodies[0].thickness_m.expect("disk thickness"),
        fe.youngs_modulus_pa.expect("E"),
        fe.poisson_ratio.expect("nu"),
    );
    let mut observer = LoadAtMaximum {
        tracks: &mut rec,
        pairs,
        largest_volume: f64::MIN,
        load: Vec::new(),
        history: Vec::new(),
    };
    let report = run_in_process(resolved, "plate-steel-damped", &mut observer);
    let load = observer.load;
    let history = observer.history;
    assert!(
        matches!(report.outcome, Ok(Stop::Event(Event::JetImpact { .. }))),
        "{STEEL}: {:?}",
        report.outcome
    );
    let v_max = rec.volume.iter().cloned().fold(0.0, f64::max);
    let i_max = rec.volume.iter().position(|&v| v == v_max).unwrap();
    let q_pa: Vec<f64> = load.iter().map(|q| q * pressure_pa).collect();
    let w_static = static_centre_deflection(&radii_m, &q_pa, a_m, h_m, e_pa, nu);
    let w_run = rec.uz[0][i_max] * length_m;
    println!(
        "at the maximum ({:.3} ms): load across the plate {:.3} MPa at the centre, {:.3} MPa at the rim; centre {:+.4} mm, static {:+.4} mm",
        rec.t[i_max] * time_s * 1e3,
        q_pa[0] / 1e6,
        q_pa[q_pa.len() - 1] / 1e6,
        w_run * 1e3,
        w_static * 1e3
    );
    approx::assert_relative_eq!(w_run, w_static, max_relative = 0.1);
    // Why the paper's third phase needs a plate that swings (`plate-steel-resonant`): on this
    // nearly rigid plate (it moves by a tenth of a millimetre) the load across it pushes away
    // from the bubble almost only at the start. At every radius out to R_f the load's positive
    // impulse over the collapse (from the largest volume to touchdown) is under a tenth of that
    // over the growth (on this machine: 5.6 kPa s in the growth at the centre and nothing in
    // the collapse; at R_f / 2, 3.4 and 0.12 kPa s; the largest share 0.094, next to the
    // clamped edge), so the collapse does not push a plate away as far as the start does; it
    // can only get there by swinging back on its own.
    let impulse_pa_s = pressure_pa * time_s;
    let (mut worst, mut worst_r_m) = (0.0f64, 0.0);
    for j in 0..radii_m.len() {
        let q: Vec<f64> = history.iter().map(|l| l[j]).collect();
        let growth = positive_impulse(&rec.t, &q, 0..i_max + 1);
        let collapse = positive_impulse(&rec.t, &q, i_max..q.len());
        if j == 0 || j == radii_m.len() / 2 {
            println!(
                "r = {:.3} m: positive impulse of the load {:.3} kPa s in the growth, {:.3} kPa s in the collapse",
                radii_m[j],
                growth * impulse_pa_s / 1e3,
                collapse * impulse_pa_s / 1e3
            );
        }
        assert!(growth > 0.0, "r = {} m", radii_m[j]);
        if collapse / growth > worst {
            (worst, worst_r_m) = (collapse / growth, radii_m[j]);
        }
    }
    println!("largest share of the collapse: {worst:.3} at r = {worst_r_m:.3} m");
    assert!(worst < 0.1, "{worst}");
    for (k, name) in ["plate-centre", "plate-half"].iter().enumerate() {
        let uz = &rec.uz[k];
        let events = turning_points(&rec, k, name, time_s, length_m);
        // 1. pushed away from the growing bubble (up, +1, is away from it)
        assert_eq!(events[0].then, 1, "{name}: first pushed away");
        // 2. drawn toward it near its maximum size: toward the bubble throughout
        let near_max: Vec<f64> = (0..uz.len())
            .filter(|&i| rec.volume[i] >= 0.9 * v_max)
            .map(|i| uz[i])
            .collect();
        let farthest_out = near_max.iter().cloned().fold(f64::MIN, f64::max);
        assert!(
            farthest_out < 0.0,
            "{name}: near the maximum at {:+.4} mm",
            farthest_out * length_m * 1e3
        );
        // 3. pushed away again during the collapse: from its lowest point after the maximum
        //    it moves away from the bubble, past its rest position by touchdown, and is
        //    still moving away there
        let lowest = uz[i_max..].iter().cloned().fold(f64::MAX, f64::min);
        let end = uz[uz.len() - 1];
        println!(
            "{name}: lowest in the collapse {:+.4} mm, at touchdown {:+.4} mm",
            lowest * length_m * 1e3,
            end * length_m * 1e3
        );
        assert!(lowest < 0.0, "{name}");
        assert!(
            end > 0.0,
            "{name}: at touchdown {:+.4} mm",
            end * length_m * 1e3
        );
        assert!(end > uz[uz.len() - 2], "{name}: moving away at touchdown");
    }
}

/// `plate-steel-resonant`: a steel plate (14 mm) whose first wet mode rings at about the
/// bubble's period gives the whole of the paper's Figure 3b, undamped, at the centre and at
/// R_f / 2: pushed away from the growing bubble; moving toward it at the bubble's largest
/// volume; pushed away again during the collapse; its largest displacement away from the
/// bubble in the last tenth of the time to touchdown, beyond the first push. On this machine:
/// at the centre +17.3 mm at 3.48 ms, -30.1 mm at 10.23 ms, +20.8 mm at touchdown (16.82 ms,
/// still moving away); at R_f / 2 +9.0, -15.9, +11.2 mm; energy drift 2.2e-3. Its first wet
/// period is 1.03 times the bubble's free-field period (15.15 ms). cases/plate-thickness-sweep.sh
/// shows that steel plates 1-2 mm thicker or thinner (first wet periods 0.86 and 1.15 bubble
/// periods) do not: the trend is the plate's resonance with the bubble, and the paper's stated
/// plate (`plate-flexible`, 4.7 bubble periods) is far from it.
#[test]
fn steel_plate_ringing_at_the_bubbles_period_gives_the_whole_of_figure_3b() {
    const RESONANT: &str = "plate-steel-resonant.toml";
    let resolved = resolve_str(&case_text(RESONANT)).unwrap();
    let fe = &resolved.case.bodies[0].structure.as_ref().unwrap();
    assert_eq!(fe.rayleigh_alpha_per_s.unwrap_or(0.0), 0.0, "{RESONANT}");
    assert_eq!(fe.rayleigh_beta_s.unwrap_or(0.0), 0.0, "{RESONANT}");
    // the plate's first wet period against the bubble's free-field period (`bubblefsi modes`)
    let report =
        coordinator::io::modes::structure_modes(resolve_str(&case_text(RESONANT)).unwrap(), 1)
            .unwrap();
    let bubble_period_s = report.bubble_period_s.expect("a bubble that collapses");
    let plate_period_s = 1.0 / report.structures[0].wet_hz[0];
    println!(
        "first wet period {:.2} ms, bubble period {:.2} ms",
        plate_period_s * 1e3,
        bubble_period_s * 1e3
    );
    approx::assert_relative_eq!(plate_period_s, bubble_period_s, max_relative = 0.1);

    let mut rec = probe_tracks(&resolved, RESONANT);
    let (time_s, length_m) = (resolved.scales.time_s, resolved.scales.length_m);
    let report = run_in_process(resolved, "plate-steel-resonant", &mut rec);
    assert!(
        matches!(report.outcome, Ok(Stop::Event(Event::JetImpact { .. }))),
        "{RESONANT}: {:?}",
        report.outcome
    );
    // an undamped coupled run keeps its energy to 0.5 %
    let drift = report.summary.energy.max_relative_drift;
    println!("energy drift {drift:.2e}");
    assert!(drift.abs() < 5e-3, "{RESONANT}: energy drift {drift}");
    let v_max = rec.volume.iter().cloned().fold(0.0, f64::max);
    let i_max = rec.volume.iter().position(|&v| v == v_max).unwrap();
    let t_end = *rec.t.last().unwrap();
    for (k, name) in ["plate-centre", "plate-half"].iter().enumerate() {
        let uz = &rec.uz[k];
        let events = turning_points(&rec, k, name, time_s, length_m);
        let turns: Vec<&DisplacementEvent> = events.iter().filter(|e| e.event == "turn").collect();
        // 1. pushed away from the growing bubble (up, +1, is away from it), turning before
        //    the bubble's maximum
        assert_eq!(events[0].then, 1, "{name}: first pushed away");
        assert!(turns[0].then == -1 && turns[0].t_s < rec.t[i_max], "{name}");
        // 2. drawn toward the bubble near its maximum size
        assert!(
            uz[i_max + 1] < uz[i_max],
            "{name}: moving toward the bubble at its maximum"
        );
        // 3. pushed away again during the collapse
        assert!(
            turns.iter().any(|e| e.then == 1 && e.t_s > rec.t[i_max]),
            "{name}: no turn away from the bubble in the collapse"
        );
        // 4. its largest displacement away from the bubble near touchdown, beyond the first push
        let i_away = (0..uz.len()).fold(0, |a, i| if uz[i] > uz[a] { i } else { a });
        println!(
            "{name}: largest away from the bubble {:+.4} mm at {:.3} ms (touchdown {:.3} ms)",
            uz[i_away] * length_m * 1e3,
            rec.t[i_away] * time_s * 1e3,
            t_end * time_s * 1e3
        );
        assert!(
            rec.t[i_away] >= 0.9 * t_end,
            "{name}: largest push not near touchdown"
        );
        assert!(
            uz[i_away] > turns[0].uz_m,
            "{name}: not beyond the first push"
        );
    }
}
