//! Time per implicit step against the number of degrees of freedom (clamped plates meshed
//! radial x thickness), with and without numeric refactorisation of the effective matrix (the
//! symbolic analysis is done once when the model is built). Kept short: 10 samples per case.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::{Duration, Instant};
use struct_fe::*;

fn plate(radial: usize, thickness: usize) -> Model {
    let mesh = PlateMesh::simple(1.0, 0.05, radial, thickness)
        .generate()
        .unwrap();
    let mat = Material::isotropic("steel", 200e9, 0.3, 7850.0).with_rayleigh(1.0, 1e-6);
    let mut spec = ModelSpec::new(mesh, vec![mat]);
    spec.supports = vec![Support::clamp("edge")];
    spec.wetted_group = Some("bottom".into());
    Model::new(spec).unwrap()
}

fn bench_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("struct_fe_step");
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(300));
    group.measurement_time(Duration::from_secs(2));
    for (radial, thickness) in [(50, 9), (250, 19), (500, 99)] {
        let t0 = Instant::now();
        let model = plate(radial, thickness);
        let build = t0.elapsed();
        let dofs = model.equations();
        let nnz = model.pattern.nnz();
        let n_wet = model.wetted.nodes_rz_m.len();
        eprintln!("model {radial} x {thickness}: {dofs} DOFs, {nnz} stored non-zeros (lower), assembly + symbolic analysis {:.3} s", build.as_secs_f64());
        let mut s = TransientSolver::new(
            model,
            TimeScheme::GeneralizedAlpha { rho_inf: 0.8 },
            &vec![0.0; n_wet],
            InitialState::Rest,
        )
        .unwrap();
        let p = vec![1e4; n_wet];
        s.advance(1e-5, &p).unwrap();
        group.bench_with_input(BenchmarkId::new("same_dt", dofs), &dofs, |b, _| {
            b.iter(|| s.advance(1e-5, &p).unwrap())
        });
        let mut k = 0u64;
        group.bench_with_input(
            BenchmarkId::new("new_dt_refactorise", dofs),
            &dofs,
            |b, _| {
                b.iter(|| {
                    k += 1;
                    // a different dt every step forces a numeric refactorisation
                    s.advance(1e-5 * (1.0 + 1e-3 * (k % 2) as f64), &p).unwrap()
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, bench_steps);
criterion_main!(benches);
