//! Thick sphere under internal pressure (Lamé) and the breathing mode of a thin sphere in
//! vacuum. Reference values: docs/REFERENCES.md s. 6 (and s. 9 for the locking figures).

use struct_fe::*;

const E_PA: f64 = 200e9;
const RHO: f64 = 7850.0;

fn sphere(
    inner: f64,
    outer: f64,
    around: usize,
    through: usize,
    nu: f64,
    form: Formulation,
) -> Model {
    sphere_with_mass(
        inner,
        outer,
        around,
        through,
        nu,
        form,
        MassMatrix::Consistent,
    )
}

fn sphere_with_mass(
    inner: f64,
    outer: f64,
    around: usize,
    through: usize,
    nu: f64,
    form: Formulation,
    mass: MassMatrix,
) -> Model {
    let mesh = SphereMesh {
        inner_radius_m: inner,
        outer_radius_m: outer,
        circumferential_elements: around,
        thickness_elements: through,
        centre_z_m: 0.0,
    }
    .generate()
    .unwrap();
    let mut spec = ModelSpec::new(mesh, vec![Material::isotropic("steel", E_PA, nu, RHO)]);
    spec.formulation = form;
    spec.mass_matrix = mass;
    spec.wetted_group = Some("inner".into());
    Model::new(spec).unwrap()
}

/// Lamé: u(r) = p a^3 / (E (b^3 - a^3)) [ (1 - 2 nu) r + (1 + nu) b^3 / (2 r^2) ].
fn lame_u(p: f64, a: f64, b: f64, nu: f64, r: f64) -> f64 {
    p * a.powi(3) / (E_PA * (b.powi(3) - a.powi(3)))
        * ((1.0 - 2.0 * nu) * r + (1.0 + nu) * b.powi(3) / (2.0 * r * r))
}

/// Mean radial (spherical) displacement of the inner-surface nodes.
fn inner_radial_displacement(model: &Model, p: f64) -> f64 {
    // pressure on the inner wetted surface pushes outward: the outward normal of the
    // structure there points to the centre, the force is along minus it.
    let f = model.load(&vec![p; model.wetted.nodes_rz_m.len()]).unwrap();
    let u = model.static_solve(&f).unwrap();
    let nodes = &model.wetted.structure_nodes;
    let d = model.probe(&u, nodes);
    let mut sum = 0.0;
    for (k, &n) in nodes.iter().enumerate() {
        let x = model.mesh.nodes_rz_m[n];
        let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
        sum += (d[k][0] * x[0] + d[k][1] * x[1]) / r;
    }
    sum / nodes.len() as f64
}

#[test]
fn lame_thick_sphere_bbar_and_locking() {
    // a = 1 m, b = 2 m, p = 1 MPa, 16 elements along the meridian x 8 through the thickness
    // (an "8 x 16" mesh read as 8 through x 16 around; with 8 around the faceting alone costs
    // 0.8 %). Tolerances: B-bar 1 %; incompatible modes 1 % at nu = 0.3 and no more than 10 %
    // low at 0.4999 (they partly lock in axisymmetry, the hoop strain having no enhanced mode);
    // plain within 1 % at 0.3 and locked below 0.2 of the exact value at 0.4999
    // (docs/REFERENCES.md s. 9: 0.02-0.07).
    let (a, b, p) = (1.0, 2.0, 1.0e6);
    for nu in [0.3, 0.4999] {
        let exact = lame_u(p, a, b, nu, a);
        for form in [
            Formulation::MeanDilatation,
            Formulation::IncompatibleModes,
            Formulation::Plain,
        ] {
            let model = sphere(a, b, 16, 8, nu, form);
            let u = inner_radial_displacement(&model, p);
            println!(
                "Lame nu = {nu}: {form:?} u(a) = {u:.6e} m, exact {exact:.6e} m, ratio {:.5}",
                u / exact
            );
            match form {
                Formulation::MeanDilatation => assert!((u / exact - 1.0).abs() < 0.01),
                Formulation::IncompatibleModes if nu > 0.49 => {
                    assert!((u / exact - 1.0).abs() < 0.10)
                }
                Formulation::IncompatibleModes => assert!((u / exact - 1.0).abs() < 0.01),
                Formulation::Plain if nu > 0.49 => {
                    assert!(u / exact < 0.2, "plain element should lock")
                }
                Formulation::Plain => assert!((u / exact - 1.0).abs() < 0.01),
            }
        }
    }
}

/// omega a sqrt(rho/E) of the breathing mode (h/a = 0.01875, a the mid-surface radius,
/// nu = 0.3) and the mass-weighted projection of that mode on the uniform radial field.
fn breathing(around: usize, mass: MassMatrix) -> (f64, f64) {
    let a = 1.0;
    let h = 0.01875 * a;
    let model = sphere_with_mass(
        a - h / 2.0,
        a + h / 2.0,
        around,
        1,
        0.3,
        Formulation::IncompatibleModes,
        mass,
    );
    let modes = natural_modes(&model, model.equations()).unwrap();
    // breathing mode: the largest mass-weighted projection on the uniform radial field.
    let radial: Vec<[f64; 2]> = model
        .mesh
        .nodes_rz_m
        .iter()
        .map(|x| {
            let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
            [x[0] / r, x[1] / r]
        })
        .collect();
    let e = model.restrict(&radial);
    let mut me = vec![0.0; e.len()];
    model.pattern.mul(&model.mass, &e, &mut me);
    let norm: f64 = e.iter().zip(&me).map(|(a, b)| a * b).sum::<f64>().sqrt();
    let (best, proj) = modes
        .iter()
        .enumerate()
        .map(|(i, m)| {
            (
                i,
                m.shape
                    .iter()
                    .zip(&me)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    .abs()
                    / norm,
            )
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    // the free sphere keeps its rigid axial translation as a zero-frequency mode
    assert!(modes[0].omega_rad_s < 1e-6 * modes[best].omega_rad_s);
    (modes[best].omega_rad_s * a * (RHO / E_PA).sqrt(), proj)
}

#[test]
fn thin_sphere_breathing_mode_in_vacuum() {
    // Exact 3D elasticity at h/a = 0.01875: omega a sqrt(rho/E) = 1.69037 (docs/REFERENCES.md
    // s. 6).
    // 16 elements around, 1 through. The lumped mass sits on the nodes, which lie on the true
    // sphere, and meets 0.1 %; the consistent mass also weighs the chords, which lie inside
    // the sphere (faceting), and is within 0.5 % at 16 and 0.1 % at 32 elements.
    let exact = 1.69037;
    for (around, mass, tol) in [
        (16, MassMatrix::Lumped, 1e-3),
        (16, MassMatrix::Consistent, 5e-3),
        (32, MassMatrix::Consistent, 1e-3),
    ] {
        let (w, proj) = breathing(around, mass);
        println!(
            "thin sphere breathing, {around} x 1, {mass:?} mass: omega a sqrt(rho/E) = {w:.6} (exact 1.69037), ratio {:.6}, projection {proj:.5}",
            w / exact
        );
        assert!(proj > 0.99);
        assert!((w / exact - 1.0).abs() < tol);
    }
}
