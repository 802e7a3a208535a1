//! Shared builders for the validation tests.
#![allow(dead_code)]

use struct_fe::*;

pub const STEEL_E_PA: f64 = 200e9;
pub const STEEL_RHO: f64 = 7850.0;

/// Flexural rigidity D = E h^3 / (12 (1 - nu^2)).
pub fn flexural_rigidity(e: f64, h: f64, nu: f64) -> f64 {
    e * h.powi(3) / (12.0 * (1.0 - nu * nu))
}

/// Circular plate a = 1 m, a/h = 80, steel with nu = 0.3, wetted on top.
pub fn plate_model(
    radial: usize,
    thickness: usize,
    supports: Vec<Support>,
    formulation: Formulation,
) -> Model {
    let h = 1.0 / 80.0;
    let mesh = PlateMesh::simple(1.0, h, radial, thickness)
        .generate()
        .unwrap();
    let mut spec = ModelSpec::new(
        mesh,
        vec![Material::isotropic("steel", STEEL_E_PA, 0.3, STEEL_RHO)],
    );
    spec.formulation = formulation;
    spec.supports = supports;
    spec.wetted_group = Some("top".into());
    Model::new(spec).unwrap()
}

/// Mean axial displacement of the nodes of a group.
pub fn mean_uz(model: &Model, u: &[f64], group: &str) -> f64 {
    let nodes = model.mesh.group_nodes(group).unwrap();
    let p = model.probe(u, &nodes);
    p.iter().map(|d| d[1]).sum::<f64>() / p.len() as f64
}
