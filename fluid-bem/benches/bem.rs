//! Speed of the axisymmetric BEM:
//! - `kernel`: one ring-kernel evaluation (G and dG/dn, elliptic integrals by AGM);
//! - `kernel_six_points`: a segment's six Gauss points one at a time and batched;
//! - `assemble/N`: the operators for a sphere of N segments (N + 1 collocation nodes);
//! - `lu/N`: the dense LU of the mixed system;
//! - `step/N`: one accepted Dormand-Prince step of a free-field bubble (6 solves);
//! - `free_field_cycle`: the whole `rayleigh-free-field` case (one cycle) at its default resolution.
//!
//! Figures are recorded in BENCHMARKS.md.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use fluid_bem::bem::{assemble, MixedSystem, QuadratureOptions, Wall};
use fluid_bem::dynamics::Simulation;
use fluid_bem::kernels::{ring, ring_batch, SourcePoint, RING_LANES};
use fluid_bem::mesh::{BoundaryKind, Geometry, Topology};
use fluid_bem::scene::{BubbleSpec, Numerics, Scene};
use std::f64::consts::PI;

fn sphere(n_seg: usize) -> (Topology, Geometry) {
    let mut t = Topology::default();
    t.push_surface("s", BoundaryKind::Dirichlet, n_seg + 1, &[]);
    let th: Vec<f64> = (0..=n_seg).map(|i| PI * i as f64 / n_seg as f64).collect();
    let r: Vec<f64> = th
        .iter()
        .enumerate()
        .map(|(i, a)| if i == 0 || i == n_seg { 0.0 } else { a.sin() })
        .collect();
    let z: Vec<f64> = th.iter().map(|a| a.cos()).collect();
    let g = Geometry::new(&t, &r, &z, 6).unwrap();
    (t, g)
}

/// `cases/rayleigh-free-field.toml` as a scene, built here (the case schema is the
/// coordinator's): R0 = 0.1485 R_max (its R_max is 1.000 m), P_g0 = 100 P_o, k = 1.25, to
/// 0.21 s = 2.1 T (T = R_max sqrt(rho / P_o) = 0.1 s), on `segments` bubble segments.
fn free_field_scene(segments: usize) -> Scene {
    Scene {
        bubble: BubbleSpec {
            initial_radius: 0.1485,
            center_z: 0.0,
            strength: 100.0,
            polytropic_index: 1.25,
            vapour_pressure: 0.0,
            surface_tension: 0.0,
            segments,
            initial_potential: 0.0,
        },
        gravity: 0.0,
        wall: Wall::None,
        bodies: Vec::new(),
        probes: Vec::new(),
        numerics: Numerics::default(),
        end_time: 2.1,
    }
}

fn benches(c: &mut Criterion) {
    c.bench_function("kernel", |b| {
        let s = SourcePoint {
            r: 0.7,
            z: 0.2,
            nr: 0.6,
            nz: 0.8,
        };
        b.iter(|| ring(black_box(s), black_box(0.3), black_box(-0.4)))
    });
    // A segment's six Gauss points, one at a time and as one batch (the assembly's way).
    let six: Vec<SourcePoint> = (0..6)
        .map(|i| {
            let angle = 0.3 + 0.05 * i as f64;
            SourcePoint {
                r: 0.7 + 0.02 * i as f64,
                z: 0.2 - 0.03 * i as f64,
                nr: angle.cos(),
                nz: angle.sin(),
            }
        })
        .collect();
    c.bench_function("kernel_six_points/one_at_a_time", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for s in &six {
                let (g, h) = ring(black_box(*s), black_box(0.3), black_box(-0.4));
                acc += g + h;
            }
            acc
        })
    });
    c.bench_function("kernel_six_points/batched", |b| {
        let mut out = [(0.0, 0.0); RING_LANES];
        b.iter(|| {
            ring_batch(black_box(&six), black_box(0.3), black_box(-0.4), &mut out);
            out.iter().take(6).map(|(g, h)| g + h).sum::<f64>()
        })
    });
    let q = QuadratureOptions::default();
    let mut g = c.benchmark_group("assemble");
    for n in [16usize, 24, 32, 48, 64, 96, 128] {
        let (_, geom) = sphere(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &geom, |b, geom| {
            b.iter(|| assemble(geom, Wall::None, &q, None))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("lu");
    for n in [24usize, 64, 128] {
        let (t, geom) = sphere(n);
        let ops = assemble(&geom, Wall::None, &q, None);
        g.bench_with_input(BenchmarkId::from_parameter(n), &ops, |b, ops| {
            b.iter(|| MixedSystem::new(ops, &geom, &t))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("step");
    g.sample_size(20);
    for n in [16usize, 24, 32, 48, 64] {
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_batched(
                || Simulation::new(free_field_scene(n)).unwrap(),
                |mut sim| sim.step().unwrap(),
                criterion::BatchSize::LargeInput,
            )
        });
    }
    g.finish();
    let mut g = c.benchmark_group("cycle");
    g.sample_size(10);
    g.bench_function("free_field_cycle", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(free_field_scene(24)).unwrap();
            fluid_bem::driver::drive(&mut sim, &mut fluid_bem::driver::NoObserver)
                .0
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(fluid, benches);
criterion_main!(fluid);
