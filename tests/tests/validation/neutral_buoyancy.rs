//! `[body.structure] neutrally_buoyant`: a body whose weight is taken equal to its buoyancy
//! stays where it is in still liquid, while the same body without it sinks as Newton and the
//! sphere's added mass say. Still liquid: the only bubble is a small one in equilibrium (its gas
//! at the ambient pressure) 20 body radii above, which only begins to rise in the runs: 50 ms
//! for the rigid sphere, 10 ms for the elastic shell, whose coupling windows take about seven
//! iterations each (in 10 ms the heavy shell sinks 0.21 mm, 0.03 % from Newton's value, and the
//! neutral one moves 5.5e-8 m).

use bubblefsi_tests::{run_in_process, NodeTracks};
use coordinator::case::resolve_str;
use fluid_bem::driver::Stop;
use std::f64::consts::PI;

/// A sphere of radius 1 m in water, in gravity, with the given `[body.structure]` lines.
fn case(structure: &str, end_s: f64) -> String {
    format!(
        r#"
name = "neutral-buoyancy"
geometry = "axisymmetric"
[liquid]
density_kg_m3 = 1000.0
ambient_pressure_pa = 200000.0
vapour_pressure_pa = 0.0
gravity_m_s2 = 9.81
surface_tension_n_m = 0.0
[bubble]
center_m = [0.0, 0.0, 20.0]
initial_radius_m = 0.05
initial_gas_pressure_pa = 200000.0
polytropic_index = 1.4
[[body]]
name = "sphere"
shape = "sphere"
center_m = [0.0, 0.0, 0.0]
radius_m = 1.0
segments = 24
motion = "structure"
[body.structure]
{structure}
[numerics]
bubble_segments = 12
[output]
vtk_interval = 0
[time]
end_s = {end_s}
"#
    )
}

/// The axial displacement of the sphere's centre at the end of the run, m: the mean of its
/// two poles' (which a symmetric deformation of a shell leaves alone).
fn displacement_at_end(structure: &str, end_s: f64) -> f64 {
    let resolved = resolve_str(&case(structure, end_s)).unwrap();
    let length_m = resolved.scales.length_m;
    let bottom_pole = resolved.scene.bodies[0].geometry.len() - 1;
    let mut poles = NodeTracks::new(vec![(0, 0), (0, bottom_pole)]);
    let report = run_in_process(resolved, "neutral-buoyancy", &mut poles);
    // the run ends at its end time (the small bubble rises in gravity and would, much later,
    // form a jet of its own)
    assert!(
        matches!(report.outcome, Ok(Stop::EndTime)),
        "{:?}",
        report.outcome
    );
    let last = |k: usize| *poles.uz[k].last().expect("steps");
    0.5 * (last(0) + last(1)) * length_m
}

/// Runs `structure` for `end_s`, heavy and then neutrally buoyant: heavy, its centre sinks as
/// (m + rho V / 2) a = (m - rho V) g says for `ratio` = m / (rho V), within `heavy_tolerance`;
/// neutrally buoyant, it moves less than `neutral_fraction` of that.
fn sinks_heavy_and_stays_neutral(
    label: &str,
    structure: &str,
    ratio: f64,
    heavy_tolerance: f64,
    neutral_fraction: f64,
    end_s: f64,
) {
    let sinking = displacement_at_end(structure, end_s);
    let expected = -0.5 * 9.81 * (ratio - 1.0) / (ratio + 0.5) * end_s * end_s;
    println!("{label}, heavy: {sinking:.5e} m against {expected:.5e} m");
    assert!(
        (sinking / expected - 1.0).abs() < heavy_tolerance,
        "{label}: {sinking} against {expected}"
    );
    let neutral = displacement_at_end(&format!("{structure}\nneutrally_buoyant = true"), end_s);
    println!("{label}, neutrally buoyant: {neutral:.3e} m");
    assert!(
        neutral.abs() < neutral_fraction * expected.abs(),
        "{label}: {neutral}"
    );
}

#[test]
fn a_neutrally_buoyant_rigid_sphere_stays_and_a_heavy_one_sinks() {
    // three times the water it displaces
    let displaced_kg = 1000.0 * 4.0 / 3.0 * PI;
    let mass = format!("kind = \"rigid\"\nmass_kg = {}", 3.0 * displaced_kg);
    sinks_heavy_and_stays_neutral("rigid sphere", &mass, 3.0, 0.01, 1e-4, 0.05);
}

#[test]
fn a_neutrally_buoyant_elastic_shell_stays_and_a_heavy_one_sinks() {
    // a steel shell a tenth of its radius thick: 2.2 times the water it displaces (the
    // rigid-body estimate of its centre's motion, which the mean of its poles follows within
    // 1 % as the rigid sphere's does: the shell's deformation under its weight and the
    // liquid's pressure moves its poles symmetrically)
    let shell = "kind = \"fe\"\nthickness_m = 0.1\nyoungs_modulus_pa = 2.0e11\npoisson_ratio = 0.3\ndensity_kg_m3 = 7850.0\nscheme = { generalized_alpha_rho_inf = 0.8 }";
    let ratio = 7.85 * (1.0 - 0.9f64.powi(3));
    sinks_heavy_and_stays_neutral("steel shell", shell, ratio, 0.01, 1e-3, 0.01);
}
