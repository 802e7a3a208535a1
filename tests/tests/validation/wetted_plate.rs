//! A clamped circular plate wetted on one side in a rigid baffle has
//! f_wet / f_dry = 1 / sqrt(1 + Gamma rho_f a / (rho_s h)), Gamma = 0.6538 for the first
//! axisymmetric mode (docs/REFERENCES.md s. 5: the exact clamped mode shape; Lamb's 1920 value
//! 0.6689 assumes (1 - r^2)^2), within 2 %. `cases/wetted-plate.toml`: a
//! steel plate, a / h = 80, closing a dry cavity in the bottom face of a thick rigid disk.
//!
//! Two ways through the coupled system's own parts:
//! 1. modes: the BEM's added-mass operator on the plate's wetted nodes (the operator the
//!    coupled runs hand the structure, `[coupling] added_mass = true`) goes into struct-fe's
//!    mass matrix; the first mode of the plate built from the case's structure file, wet and
//!    dry;
//! 2. a run: the case run as `bubblefsi run --structure in-process` runs it, the plate ringing
//!    in the water, its period from the plate's volume history, against the dry FE frequency.
//!
//! And the factors of the second and third axisymmetric modes (0.2761, 0.1651), which the
//! single-mode formula gives exactly only as the liquid's mass goes to zero: with the
//! operator scaled down so far, all three within 1 %.

use bubblefsi_tests::{
    case_text, fitted_omega, period_from_crossings, run_in_process, wetted_added_mass_operator,
};
use coordinator::case::{resolve_str, FePlate, Resolved, StructureKind};
use coordinator::io::modes::{add_liquid_mass, fe_model, nodal_circles, wetted_displacements};
use fluid_bem::driver::{Observer, ObserverError, Stop};
use fluid_bem::dynamics::{Diagnostics, Simulation};
use fluid_bem::scene::BodyGeometry;
use std::f64::consts::PI;
use struct_fe::natural_modes;

const CASE: &str = "wetted-plate.toml";
/// The added-virtual-mass factor of the first axisymmetric mode of a clamped plate in a rigid
/// baffle, one side wetted (docs/REFERENCES.md s. 5).
const GAMMA: f64 = 0.6538;

fn plate(resolved: &Resolved) -> FePlate {
    match &resolved.structures[0].kind {
        StructureKind::FePlate(p) => p.clone(),
        other => panic!("{CASE}: the baffle's structure must be an FE plate, got {other:?}"),
    }
}

/// The liquid's loading of the plate, rho_f a / (rho_s h).
fn loading(resolved: &Resolved) -> f64 {
    let p = plate(resolved);
    resolved.scales.density_kg_m3 * p.flexible_radius_m / (p.density_kg_m3 * p.thickness_m)
}

/// f_wet / f_dry of the formula.
fn formula_ratio(resolved: &Resolved) -> f64 {
    1.0 / (1.0 + GAMMA * loading(resolved)).sqrt()
}

/// The added-virtual-mass factor a frequency ratio f_wet / f_dry implies at `loading`.
fn implied_gamma(ratio: f64, loading: f64) -> f64 {
    (1.0 / (ratio * ratio) - 1.0) / loading
}

/// First natural frequency of the plate (Hz) with the liquid's operator `s` (SI) in its mass
/// matrix (None: dry); also the operator's largest relative asymmetry.
fn first_frequency(resolved: &Resolved, s: Option<&[f64]>) -> (f64, f64) {
    let mut model = fe_model(&resolved.structures[0]).unwrap();
    let asymmetry = s.map_or(0.0, |s| add_liquid_mass(&mut model, s).unwrap());
    let modes = natural_modes(&model, 1).unwrap();
    (modes[0].frequency_hz, asymmetry)
}

#[test]
fn baffled_plate_first_mode_wet_over_dry_matches_the_added_virtual_mass_factor() {
    let text = case_text(CASE);
    let resolved = resolve_str(&text).unwrap();
    let p = plate(&resolved);
    let expected = formula_ratio(&resolved);
    let (f_dry, _) = first_frequency(&resolved, None);
    // the dry plate first: Leissa's clamped lambda^2 = 10.2158 (D = E h^3 / (12 (1 - nu^2)))
    let d = p.youngs_modulus_pa * p.thickness_m.powi(3) / (12.0 * (1.0 - p.poisson_ratio.powi(2)));
    let f_kirchhoff = 10.2158 / (2.0 * PI * p.flexible_radius_m.powi(2))
        * (d / (p.density_kg_m3 * p.thickness_m)).sqrt();
    println!("dry: FE {f_dry:.4} Hz, Kirchhoff {f_kirchhoff:.4} Hz");
    assert!((f_dry / f_kirchhoff - 1.0).abs() < 5e-3);

    let op = wetted_added_mass_operator(&text, 0);
    let (f_wet, asymmetry) = first_frequency(&resolved, Some(&op));
    let ratio = f_wet / f_dry;
    println!(
        "wet: {f_wet:.4} Hz; f_wet / f_dry = {ratio:.5}, formula (Gamma = {GAMMA}) {expected:.5} ({:+.3} %); operator asymmetry {asymmetry:.2e}",
        100.0 * (ratio / expected - 1.0)
    );
    assert!(
        (ratio / expected - 1.0).abs() < 0.02,
        "f_wet / f_dry = {ratio}, expected {expected}"
    );
    // the added mass it implies, against Gamma itself
    let implied = implied_gamma(ratio, loading(&resolved));
    println!("implied Gamma {implied:.4} (exact 0.6538, Lamb 0.6689)");
    assert!((implied / GAMMA - 1.0).abs() < 0.01, "Gamma {implied}");
}

/// The plate's volume displacement: the body's enclosed volume (only the plate moves).
struct Swept {
    body: usize,
    time_s: f64,
    volume_m3: f64,
    t: Vec<f64>,
    v: Vec<f64>,
}

impl Observer for Swept {
    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        let k = &sim.snapshot().bodies[self.body];
        let g = BodyGeometry {
            r: k.component(0),
            z: k.component(1),
            corners: Vec::new(),
        };
        self.t.push(d.t * self.time_s);
        self.v.push(g.polygon_volume() * self.volume_m3);
        Ok(())
    }
}

#[test]
fn baffled_plate_rings_in_the_water_at_the_wet_frequency() {
    let resolved = resolve_str(&case_text(CASE)).unwrap();
    let expected = formula_ratio(&resolved);
    let (f_dry, _) = first_frequency(&resolved, None);
    let scales = resolved.scales;
    let body = resolved.structures[0].body;
    let mut rec = Swept {
        body,
        time_s: scales.time_s,
        volume_m3: scales.volume_m3(),
        t: Vec::new(),
        v: Vec::new(),
    };
    let report = run_in_process(resolved, "wetted-plate", &mut rec);
    assert!(
        matches!(report.outcome, Ok(Stop::EndTime)),
        "{:?}",
        report.outcome
    );
    let (measured, halves) = period_from_crossings(&rec.t, &rec.v);
    let fitted = 2.0 * PI / fitted_omega(&rec.t, &rec.v, 2.0 * PI / measured);
    let ratio = 1.0 / (measured * f_dry);
    println!(
        "{} steps, {:.2} coupling iterations per window; wet period {measured:.6e} s ({halves} half periods; fit {fitted:.6e} s): f_wet / f_dry = {ratio:.5}, formula {expected:.5} ({:+.3} %)",
        report.summary.run.steps,
        report.summary.run.coupling_iterations.unwrap_or(0.0),
        100.0 * (ratio / expected - 1.0)
    );
    assert!(
        (ratio / expected - 1.0).abs() < 0.02,
        "f_wet / f_dry = {ratio}, expected {expected}"
    );
}

/// The added-virtual-mass factors of the first three axisymmetric modes of the clamped plate
/// in a rigid baffle, one side wetted (docs/REFERENCES.md s. 5; they take each
/// wet mode to keep its dry shape, which is exact as the liquid's mass goes to zero).
const GAMMAS: [f64; 3] = [GAMMA, 0.2761, 0.1651];

/// With the liquid's operator scaled down a thousandfold (rho_f a / (rho_s h) = 0.0102, so
/// the wet modes keep their dry shapes up to terms of that order), the BEM's added mass gives
/// each of the first three modes (0, 1, 2 nodal circles) its factor within 1 %.
/// At the case's own loading (10.2) the liquid couples the dry modes, and the higher ones'
/// factors drop well below the single-mode values (0.230 and 0.137 against 0.276 and 0.165):
/// that is the formula's limit, not the BEM's, so only the first mode is held to it there.
#[test]
fn baffled_plate_added_mass_factors_of_three_modes_in_the_light_liquid_limit() {
    let text = case_text(CASE);
    let resolved = resolve_str(&text).unwrap();
    let scale = 1e-3;
    let loading = scale * loading(&resolved);
    let operator: Vec<f64> = wetted_added_mass_operator(&text, 0)
        .iter()
        .map(|v| v * scale)
        .collect();
    let dry = natural_modes(&fe_model(&resolved.structures[0]).unwrap(), 3).unwrap();
    let mut model = fe_model(&resolved.structures[0]).unwrap();
    add_liquid_mass(&mut model, &operator).unwrap();
    let wet = natural_modes(&model, 3).unwrap();
    for (k, expected) in GAMMAS.iter().enumerate() {
        assert_eq!(
            nodal_circles(&model, &wetted_displacements(&model, &wet[k].shape)),
            Some(k),
            "mode {k}"
        );
        let ratio = wet[k].frequency_hz / dry[k].frequency_hz;
        let implied = implied_gamma(ratio, loading);
        println!(
            "mode with {k} nodal circles: f_wet / f_dry = {ratio:.7}, Gamma {implied:.4} (reference {expected}, {:+.2} %)",
            100.0 * (implied / expected - 1.0)
        );
        assert!(
            (implied / expected - 1.0).abs() < 0.01,
            "mode {k}: Gamma {implied}, expected {expected}"
        );
    }
}
