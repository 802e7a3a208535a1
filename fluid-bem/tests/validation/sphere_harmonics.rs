//! The 3D boundary operators on the unit sphere against their spectrum (issue 17, acceptance
//! 1). For a spherical harmonic Y_l of degree l on the unit sphere,
//!
//!   int Y_l(y) / |x - y| dS_y = 4 pi / (2 l + 1) Y_l(x),
//!   int Y_l(y) n . (x - y) / |x - y|^3 dS_y = -2 pi / (2 l + 1) Y_l(x)     (n outwards),
//!
//! (the second from n . (x - y) = -|x - y|^2 / 2 on the unit sphere), i.e. 1/(2l+1) and
//! -1/(2(2l+1)) per 4 pi (docs/REFERENCES.md s. 13). The test applies the discrete operators of
//! `fluid_bem::triangulated` (flat triangles, linear elements, nodal collocation) to the zonal
//! harmonic P_l(a . x) about a tilted axis a, on octahedral spheres of 66, 258 and 1026 nodes,
//! and asserts second-order convergence of the largest nodal error with the edge length.
//!
//! The double layer is taken with its free term, as the solver uses it: `h + 2 pi I`, the
//! smooth sphere's free term 2 pi put back. The bare principal value at a node is off by O(h):
//! the polyhedron's vertex is a cone whose interior solid angle falls short of 2 pi by about
//! 2 sqrt(pi delta), delta ~ h^2 its angular defect (a circular cone of half-angle pi/2 - e
//! has 2 pi (1 - sin e) and defect pi e^2); the rigid-mode free term cancels that exactly.

use fluid_bem::triangulated::mesh::{Facet, TriangleMesh};
use fluid_bem::triangulated::operators::{
    assemble, curved_patches, flat_patches, TriangleQuadrature,
};
use fluid_bem::triangulated::symmetry::Image;
use std::f64::consts::PI;

fn legendre(l: usize, x: f64) -> f64 {
    match l {
        0 => 1.0,
        1 => x,
        2 => 0.5 * (3.0 * x * x - 1.0),
        3 => 0.5 * (5.0 * x.powi(3) - 3.0 * x),
        4 => (35.0 * x.powi(4) - 30.0 * x * x + 3.0) / 8.0,
        _ => unreachable!("degrees 0-4"),
    }
}

/// Largest nodal error of the single and double layers applied to P_l(a . x), relative to the
/// exact eigenvalue times max |P_l|, and the mesh's longest edge.
fn errors(level: usize, curved: bool) -> (f64, Vec<(f64, f64)>) {
    let mesh = TriangleMesh::octahedral_sphere(level, 1.0, [0.0; 3], &[]);
    let facets: Vec<Facet> = (0..mesh.triangles.len())
        .map(|t| mesh.facet(&mesh.nodes, t))
        .collect();
    let edge = facets.iter().map(Facet::diameter).fold(0.0, f64::max);
    let q = TriangleQuadrature::default();
    // curved: the quadratic patches from the sphere's own normals (x itself)
    let patches = if curved {
        curved_patches(&mesh, &mesh.nodes, &mesh.nodes)
    } else {
        flat_patches(&mesh, &mesh.nodes)
    };
    let ops = assemble(&mesh, &mesh.nodes, &patches, &[Image::IDENTITY], &q);
    let n = ops.n;
    let a = {
        let v = [1.0f64, 2.0, 3.0];
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / l)
    };
    let per_degree = (0..=4)
        .map(|l| {
            let f: Vec<f64> = mesh
                .nodes
                .iter()
                .map(|p| legendre(l, a[0] * p[0] + a[1] * p[1] + a[2] * p[2]))
                .collect();
            let scale = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let lambda_g = 4.0 * PI / (2 * l + 1) as f64;
            let lambda_h = -2.0 * PI / (2 * l + 1) as f64;
            let (mut eg, mut eh) = (0.0f64, 0.0f64);
            for i in 0..n {
                let (h, g) = (&ops.h[i * n..(i + 1) * n], &ops.g[i * n..(i + 1) * n]);
                let gf: f64 = g.iter().zip(&f).map(|(a, b)| a * b).sum();
                let hf: f64 = h.iter().zip(&f).map(|(a, b)| a * b).sum::<f64>() + 2.0 * PI * f[i];
                eg = eg.max((gf - lambda_g * f[i]).abs() / (lambda_g.abs() * scale));
                eh = eh.max((hf - lambda_h * f[i]).abs() / (lambda_h.abs() * scale));
            }
            (eg, eh)
        })
        .collect();
    (edge, per_degree)
}

#[test]
fn single_and_double_layers_on_the_unit_sphere_have_the_harmonics_spectrum_to_second_order() {
    for curved in [false, true] {
        spectrum(curved);
    }
}

/// The table and the assertions for flat or curved triangles.
fn spectrum(curved: bool) {
    let levels = [4, 8, 16];
    let results: Vec<(f64, Vec<(f64, f64)>)> = levels.iter().map(|&l| errors(l, curved)).collect();
    println!("{} triangles:", if curved { "curved" } else { "flat" });
    println!(
        "| nodes | longest edge | l | single-layer error | rate | double-layer error | rate |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (k, (&level, (edge, per_degree))) in levels.iter().zip(&results).enumerate() {
        for (l, &(eg, eh)) in per_degree.iter().enumerate() {
            let rates = if k == 0 {
                ("".to_string(), "".to_string())
            } else {
                let (e0, prev) = &results[k - 1];
                let dl = (e0 / edge).ln();
                (
                    format!("{:.2}", (prev[l].0 / eg).ln() / dl),
                    format!("{:.2}", (prev[l].1 / eh).ln() / dl),
                )
            };
            println!(
                "| {} | {edge:.4} | {l} | {eg:.2e} | {} | {eh:.2e} | {} |",
                4 * level * level + 2,
                rates.0,
                rates.1
            );
        }
    }
    let (e_coarse, coarse) = &results[1];
    let (e_fine, fine) = &results[2];
    let dl = (e_coarse / e_fine).ln();
    for l in 0..=4 {
        let rate_g = (coarse[l].0 / fine[l].0).ln() / dl;
        assert!(rate_g > 1.7, "single layer, degree {l}: rate {rate_g:.2}");
        // degree 0 is the rigid mode, exact to round-off by the free term's construction
        if l == 0 {
            assert!(
                fine[0].1 < 1e-13,
                "double layer, degree 0: {:.2e}",
                fine[0].1
            );
        } else {
            let rate_h = (coarse[l].1 / fine[l].1).ln() / dl;
            assert!(rate_h > 1.7, "double layer, degree {l}: rate {rate_h:.2}");
        }
        // every degree's eigenvalue is there at 1026 nodes, to within 10 %
        assert!(
            fine[l].0 < 0.1 && fine[l].1 < 0.1,
            "degree {l}: {:?}",
            fine[l]
        );
    }
}
