//! Circular plate, radius/thickness 80, 20 x 1 elements, nu = 0.3: static deflection and
//! frequencies. Reference values: docs/REFERENCES.md s. 5 (Kirchhoff static deflections with
//! the solid-model shear correction; Leissa 1969 frequency parameters).

use crate::common::*;
use struct_fe::*;

const NU: f64 = 0.3;
const A_M: f64 = 1.0;
const H_M: f64 = 1.0 / 80.0;
const P_PA: f64 = 1.0e3;

/// Shear correction for a solid model: 1 + 8 (h/a)^2 / (3 (1 - nu) kappa), kappa = 5/6
/// (docs/REFERENCES.md s. 5), added as the absolute term
/// p a^4/(64 D) * 8 (h/a)^2/(3(1-nu)kappa).
fn shear_term() -> f64 {
    8.0 * (H_M / A_M).powi(2) / (3.0 * (1.0 - NU) * (5.0 / 6.0))
}

fn kirchhoff_unit() -> f64 {
    P_PA * A_M.powi(4) / (64.0 * flexural_rigidity(STEEL_E_PA, H_M, NU))
}

fn centre_deflection(model: &Model) -> f64 {
    let p = vec![P_PA; model.wetted.nodes_rz_m.len()];
    let f = model.load(&p).unwrap();
    let u = model.static_solve(&f).unwrap();
    -mean_uz(model, &u, "centre")
}

fn lambda2(model: &Model) -> f64 {
    let modes = natural_modes(model, 1).unwrap();
    let d = flexural_rigidity(STEEL_E_PA, H_M, NU);
    modes[0].omega_rad_s * A_M * A_M * (STEEL_RHO * H_M / d).sqrt()
}

#[test]
fn clamped_plate_deflection_and_frequency_20x1() {
    let model = plate_model(
        20,
        1,
        vec![Support::clamp("edge")],
        Formulation::IncompatibleModes,
    );
    // clamped: w0 = p a^4 / (64 D) (1 + shear term)
    let reference = kirchhoff_unit() * (1.0 + shear_term());
    let w = centre_deflection(&model);
    println!(
        "clamped 20x1 QM6: w0 = {w:.6e} m, reference {reference:.6e} m, ratio {:.5}",
        w / reference
    );
    assert!(
        (w / reference - 1.0).abs() < 0.005,
        "ratio {}",
        w / reference
    );
    // Leissa 1969: clamped lambda^2 = 10.2158
    let l2 = lambda2(&model);
    println!(
        "clamped 20x1 QM6: lambda^2 = {l2:.5} (reference 10.2158), ratio {:.5}",
        l2 / 10.2158
    );
    assert!((l2 / 10.2158 - 1.0).abs() < 0.005);
}

#[test]
fn simply_supported_plate_deflection_and_frequency() {
    // Simple support: u_z = 0 on every node of the rim (radial motion free).
    let model = plate_model(
        20,
        1,
        vec![Support::axial("edge")],
        Formulation::IncompatibleModes,
    );
    // w0 = (5 + nu)/(1 + nu) p a^4/(64 D) plus the same shear term as the clamped plate
    // (the shear force p r / 2 is statically determined).
    let reference = kirchhoff_unit() * ((5.0 + NU) / (1.0 + NU) + shear_term());
    let w = centre_deflection(&model);
    println!(
        "simply supported 20x1 QM6: w0 = {w:.6e} m, reference {reference:.6e} m, ratio {:.5}",
        w / reference
    );
    assert!((w / reference - 1.0).abs() < 0.01);
    // simply supported nu = 0.3: lambda^2 = 4.9351
    let l2 = lambda2(&model);
    println!(
        "simply supported 20x1 QM6: lambda^2 = {l2:.5} (reference 4.9351), ratio {:.5}",
        l2 / 4.9351
    );
    assert!((l2 / 4.9351 - 1.0).abs() < 0.01);
}

#[test]
fn plain_and_bbar_elements_shear_lock_on_the_thin_plate() {
    // docs/REFERENCES.md s. 9: at 20 x 1, plain Q4 gives w/w_K = 0.240 and B-bar 0.305.
    let reference = kirchhoff_unit();
    for (form, expected) in [
        (Formulation::Plain, 0.240),
        (Formulation::MeanDilatation, 0.305),
    ] {
        let model = plate_model(20, 1, vec![Support::clamp("edge")], form);
        let ratio = centre_deflection(&model) / reference;
        println!("clamped 20x1 {form:?}: w/w_K = {ratio:.4} (previous team measured {expected})");
        assert!(ratio < 0.4, "{form:?} should lock: {ratio}");
        assert!((ratio - expected).abs() < 0.05 * expected + 0.01);
    }
}

#[test]
fn clamped_plate_higher_modes_follow_leissa() {
    // Leissa 1969 clamped axisymmetric modes 2, 3: 39.7711, 89.1041. With 20 x 1 elements the
    // second mode is within 2 % and the third within 5 % (the mesh resolves 10 and 7 elements
    // per half-wave); in-plane modes are far higher.
    let model = plate_model(
        20,
        1,
        vec![Support::clamp("edge")],
        Formulation::IncompatibleModes,
    );
    let d = flexural_rigidity(STEEL_E_PA, H_M, NU);
    let modes = natural_modes(&model, 3).unwrap();
    let l: Vec<f64> = modes
        .iter()
        .map(|m| m.omega_rad_s * (STEEL_RHO * H_M / d).sqrt())
        .collect();
    println!("clamped 20x1 lambda^2 = {l:?}");
    assert!((l[1] / 39.7711 - 1.0).abs() < 0.02);
    assert!((l[2] / 89.1041 - 1.0).abs() < 0.05);
}
