//! Speed of the 3D BEM (`fluid_bem::triangulated`), the whole sphere (no symmetry):
//! - `assemble/N`: the single- and double-layer operators on the curved octahedral sphere of
//!   N nodes (levels 8, 16, 24, 32: 258, 1026, 2306, 4098 nodes);
//! - `lu/N`: the dense LU of its single-layer operator (the bubble's Dirichlet problem);
//! - `free_field_cycle_eighth`: the free-field bubble of docs/REFERENCES.md s. 1 for one cycle
//!   (to t = 2.1) as an eighth model at level 12 (91 nodes), the validation test's run.
//!
//! Figures are recorded in BENCHMARKS.md.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::Mat;
use fluid_bem::driver::{drive, NoObserver};
use fluid_bem::triangulated::mesh::TriangleMesh;
use fluid_bem::triangulated::operators::{assemble, curved_patches, TriangleQuadrature};
use fluid_bem::triangulated::symmetry::{Axis, Image};
use fluid_bem::triangulated::{Triangulated, TriangulatedOptions};
use fluid_bem::{BubbleSpec, Scene, Simulation};

fn free_field_scene() -> Scene {
    let bubble = BubbleSpec {
        initial_radius: 0.148509,
        center_z: 0.0,
        strength: 100.0,
        polytropic_index: 1.25,
        vapour_pressure: 0.0,
        surface_tension: 0.0,
        segments: 0,
        initial_potential: 0.0,
    };
    Scene::free_field(bubble, 1e-6, 2.1)
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("triangulated");
    group.sample_size(10);
    for level in [8, 16, 24, 32] {
        let mesh = TriangleMesh::octahedral_sphere(level, 1.0, [0.0; 3], &[]);
        let n = mesh.len();
        let patches = curved_patches(&mesh, &mesh.nodes, &mesh.nodes);
        let q = TriangleQuadrature::default();
        group.bench_with_input(BenchmarkId::new("assemble", n), &n, |b, _| {
            b.iter(|| {
                assemble(
                    &mesh,
                    &mesh.nodes,
                    black_box(&patches),
                    &[Image::IDENTITY],
                    &q,
                )
            })
        });
        let ops = assemble(&mesh, &mesh.nodes, &patches, &[Image::IDENTITY], &q);
        let g = Mat::<f64>::from_fn(n, n, |i, j| ops.g[i * n + j]);
        group.bench_with_input(BenchmarkId::new("lu", n), &n, |b, _| {
            b.iter(|| black_box(&g).partial_piv_lu())
        });
    }
    group.bench_function("free_field_cycle_eighth", |b| {
        b.iter(|| {
            let sc = free_field_scene();
            let options = TriangulatedOptions {
                level: 12,
                symmetry: vec![Axis::X, Axis::Y, Axis::Z],
                quadrature: Default::default(),
                fit_radius: 2.0,
                curved: true,
            };
            let surface = Triangulated::new(&sc, options).unwrap();
            let mut sim = Simulation::with_discretisation(sc, surface).unwrap();
            let (outcome, _) = drive(&mut sim, &mut NoObserver);
            outcome.unwrap()
        })
    });
    group.finish();
}

criterion_group!(triangulated, benches);
criterion_main!(triangulated);
