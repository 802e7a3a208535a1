//! Kernel evaluations per assembly against the N^2 Q bound (run with
//! `cargo run --release -p fluid-bem --features kernel-count --example kernel_count`).

#[cfg(feature = "kernel-count")]
fn main() {
    use fluid_bem::bem::{assemble, QuadratureOptions, Wall};
    use fluid_bem::kernels::EVALUATIONS;
    use fluid_bem::mesh::{BoundaryKind, Geometry, Topology};
    use std::f64::consts::PI;
    use std::sync::atomic::Ordering;
    let q = QuadratureOptions::default();
    println!("| segments N | nodes | evaluations per assembly | N (N+1) Q | ratio |");
    println!("|---|---|---|---|---|");
    for n in [16usize, 24, 32, 48, 64, 128] {
        let mut t = Topology::default();
        t.push_surface("s", BoundaryKind::Dirichlet, n + 1, &[]);
        let th: Vec<f64> = (0..=n).map(|i| PI * i as f64 / n as f64).collect();
        let r: Vec<f64> = th
            .iter()
            .enumerate()
            .map(|(i, a)| if i == 0 || i == n { 0.0 } else { a.sin() })
            .collect();
        let z: Vec<f64> = th.iter().map(|a| a.cos()).collect();
        let g = Geometry::new(&t, &r, &z, q.regular_points).unwrap();
        EVALUATIONS.store(0, Ordering::Relaxed);
        let _ = assemble(&g, Wall::None, &q, None);
        let count = EVALUATIONS.load(Ordering::Relaxed);
        let bound = (n * (n + 1) * q.regular_points) as u64;
        println!(
            "| {n} | {} | {count} | {bound} | {:.3} |",
            n + 1,
            count as f64 / bound as f64
        );
    }
}

#[cfg(not(feature = "kernel-count"))]
fn main() {
    eprintln!("build with --features kernel-count");
}
