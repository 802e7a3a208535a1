//! A submerged hollow elastic sphere, no bubble, breathes at
//! omega0^2 = 2 E h / ((1 - nu) a^2 (rho_s h + rho_f a)) within 1 % (docs/REFERENCES.md s. 6),
//! through the whole coupled system: `cases/breathing-sphere.toml` run as
//! `bubblefsi run --structure in-process` runs it (the BEM liquid, struct-fe's FE shell built
//! from the case's structure file, the implicit coupling), its period measured from the
//! sphere's volume history.

use bubblefsi_tests::{case_text, fitted_omega, period_from_crossings, run_in_process};
use coordinator::case::{resolve_str, Resolved, ShellMass, StructureKind};
use fluid_bem::driver::{Observer, ObserverError, Stop};
use fluid_bem::dynamics::{Diagnostics, Simulation};
use fluid_bem::scene::BodyGeometry;
use std::f64::consts::PI;

const CASE: &str = "breathing-sphere.toml";

/// Records the sphere's mean radial displacement, its volume change over its area (m): only
/// the breathing mode changes the volume (translation and the n >= 1 shape modes do not), so
/// this is the n = 0 content of the motion without the faceting's small n = 2, 4 parts.
struct Breathing {
    body: usize,
    time_s: f64,
    length_m: f64,
    radius: f64,
    v0: Option<f64>,
    t: Vec<f64>,
    w: Vec<f64>,
}

impl Observer for Breathing {
    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        let k = &sim.snapshot().bodies[self.body];
        let v = BodyGeometry {
            r: k.component(0),
            z: k.component(1),
            corners: Vec::new(),
        }
        .polygon_volume();
        let v0 = *self.v0.get_or_insert(v);
        self.t.push(d.t * self.time_s);
        self.w
            .push((v - v0) / (4.0 * PI * self.radius * self.radius) * self.length_m);
        Ok(())
    }
}

/// The shell of the case: outer radius, thickness, E, nu, density (SI).
fn shell(resolved: &Resolved) -> (f64, f64, f64, f64, f64) {
    let spec = &resolved.structures[0];
    let StructureKind::FeSphere(fe) = &spec.kind else {
        panic!("{CASE}: the sphere must be an FE shell");
    };
    let ShellMass::DensityKgM3(rho_s) = fe.shell else {
        panic!("{CASE}: give the shell's density");
    };
    (
        fe.radius_m,
        fe.thickness_m,
        fe.youngs_modulus_pa,
        fe.poisson_ratio,
        rho_s,
    )
}

/// Quasi-static exact-elasticity estimate: the Lamé stiffness of the wall between the outer
/// pressure and the outer displacement (interior pressure held), the liquid's mass
/// rho_f 4 pi b^3 on the outer surface, the wall's kinetic energy with the Lamé shape.
fn lame_omega(b: f64, h: f64, e: f64, nu: f64, rho_s: f64, rho_f: f64) -> f64 {
    let a = b - h;
    // displacement under a unit outer pressure, up to the common factor -b^3 / (E (b^3 - a^3))
    let shape = |r: f64| (1.0 - 2.0 * nu) * r + (1.0 + nu) * a.powi(3) / (2.0 * r * r);
    let u_b = b.powi(3) / (e * (b.powi(3) - a.powi(3))) * shape(b);
    let stiffness = 4.0 * PI * b * b / u_b;
    let n = 400;
    let shell_mass: f64 = (0..n)
        .map(|i| {
            let r = a + (i as f64 + 0.5) * h / n as f64;
            rho_s * 4.0 * PI * r * r * (shape(r) / shape(b)).powi(2) * h / n as f64
        })
        .sum();
    (stiffness / (rho_f * 4.0 * PI * b.powi(3) + shell_mass)).sqrt()
}

#[test]
fn submerged_hollow_sphere_breathes_at_the_thin_shell_frequency() {
    let resolved = resolve_str(&case_text(CASE)).unwrap();
    let scales = resolved.scales;
    let rho_f = scales.density_kg_m3;
    let (b, h, e, nu, rho_s) = shell(&resolved);
    let body = resolved.structures[0].body;
    let formula = |a: f64| (2.0 * e * h / ((1.0 - nu) * a * a * (rho_s * h + rho_f * a))).sqrt();
    let omega_outer = formula(b);
    let omega_mid = formula(b - 0.5 * h);
    let omega_lame = lame_omega(b, h, e, nu, rho_s, rho_f);
    let period = |omega: f64| 2.0 * PI / omega;

    // the BEM's added mass of the breathing mode: a uniform outward normal acceleration raises
    // the pressure on the sphere by rho_f a (nondimensional: rho = 1, a in R_max)
    let sim = Simulation::new(resolve_str(&case_text(CASE)).unwrap().scene).unwrap();
    let op = sim.added_mass_operator(body).unwrap();
    let k = &sim.snapshot().bodies[body];
    let n = k.len();
    let a_nd = b / scales.length_m;
    let dp: Vec<f64> = (0..n)
        .map(|i| {
            -(0..n)
                .map(|j| {
                    let [r, z] = [k.point(j)[0], k.point(j)[1]];
                    let len = r.hypot(z);
                    op[i * 2 * n + 2 * j] * r / len + op[i * 2 * n + 2 * j + 1] * z / len
                })
                .sum::<f64>()
        })
        .collect();
    let (dp_min, dp_max) = dp
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    println!(
        "BEM breathing added mass: dp/da_n = {dp_min:.5} to {dp_max:.5} over the nodes (rho_f a = {a_nd:.5})"
    );
    assert!(
        (dp_min / a_nd - 1.0).abs() < 5e-3 && (dp_max / a_nd - 1.0).abs() < 5e-3,
        "added mass of the breathing mode {dp_min}..{dp_max}, expected {a_nd}"
    );

    // the coupled run, as `bubblefsi run --structure in-process` does it
    let mut rec = Breathing {
        body,
        time_s: scales.time_s,
        length_m: scales.length_m,
        radius: a_nd,
        v0: None,
        t: Vec::new(),
        w: Vec::new(),
    };
    let started = std::time::Instant::now();
    let report = run_in_process(resolved, "breathing", &mut rec);
    let wall = started.elapsed().as_secs_f64();
    assert!(
        matches!(report.outcome, Ok(Stop::EndTime)),
        "{:?}",
        report.outcome
    );

    let (measured, halves) = period_from_crossings(&rec.t, &rec.w);
    let fitted = period(fitted_omega(&rec.t, &rec.w, 2.0 * PI / measured));
    let (lo, hi) = rec
        .w
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    println!(
        "{} steps in {wall:.1} s, {:.2} coupling iterations per window; mean radial displacement {lo:.3e} to {hi:.3e} m",
        report.summary.run.steps,
        report.summary.run.coupling_iterations.unwrap_or(0.0),
    );
    println!(
        "breathing period: measured {:.6e} s ({halves} half periods; fit {:.6e} s); formula {:.6e} s with a the outer radius ({:+.3} %), {:.6e} s with a the mid-surface radius ({:+.3} %); quasi-static Lame wall {:.6e} s ({:+.3} %)",
        measured,
        fitted,
        period(omega_outer),
        100.0 * (measured / period(omega_outer) - 1.0),
        period(omega_mid),
        100.0 * (measured / period(omega_mid) - 1.0),
        period(omega_lame),
        100.0 * (measured / period(omega_lame) - 1.0),
    );
    // the thin-shell formula within 1 %, with either radius
    for omega in [omega_outer, omega_mid] {
        assert!((measured / period(omega) - 1.0).abs() < 0.01);
        assert!((fitted / period(omega) - 1.0).abs() < 0.01);
    }
    // and the sharper reference: the liquid loads the outer surface, which moves less than the
    // mid-surface (the wall thins as it expands), so the thin shell is 0.4 % slow here; the
    // coupled system agrees with the exact-elasticity wall to its discretisation error
    assert!(
        (measured / period(omega_lame) - 1.0).abs() < 2.5e-3,
        "{measured} vs {}",
        period(omega_lame)
    );
}
