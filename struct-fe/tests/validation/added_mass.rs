//! The liquid's added-mass operator in the FE transient solver and `FeServer`
//! (`docs/PROTOCOL.md`, "The added-mass operator"; `struct_fe::dynamics` module documentation):
//!
//! 1. exactness: a step with an operator whose added mass `M_a = L S P` is symmetric equals,
//!    to round-off, the step of the same model with its mass matrix augmented by `M_a`
//!    explicitly (average acceleration, where the two are the same equations), initial
//!    acceleration included;
//! 2. the fixed point of the coupling: after a step with a general (non-symmetric) operator
//!    `S` under loads `q`, the same step without operator under `q - S a` (restored
//!    checkpoint, `a` the accelerations the first step replied) gives the same end state, for
//!    average acceleration, HHT and generalised-alpha, on a clamped plate (constrained wetted
//!    DOFs), a free plate with a rigid rim (wetted DOFs tied to one equation) and a free damped
//!    sphere (the damping correction's Woodbury under the added mass's);
//! 3. `FeServer` announces `added-mass` and answers requests with the flag through
//!    `protocol::LocalTransport` exactly as the direct solver calls;
//! 4. the cost at the size of the coupled flexible sphere (64 segments).

use std::time::Instant;

use protocol::{
    Client, ClientExpectations, GeometryKind, LoadKind, LocalTransport, StepFlags, StepRequest,
    CAP_ADDED_MASS,
};
use struct_fe::model::AddedMass;
use struct_fe::server::FeServer;
use struct_fe::{
    CoupledStructure, InitialState, Material, Model, ModelSpec, PlateMesh, SphereMesh, StructError,
    Support, TimeScheme, TransientSolver,
};

const SCHEMES: [TimeScheme; 3] = [
    TimeScheme::AverageAcceleration,
    TimeScheme::Hht { alpha: -0.1 },
    TimeScheme::GeneralizedAlpha { rho_inf: 0.8 },
];

/// A free hollow sphere (light, flexible, Rayleigh damped), wetted outside.
fn sphere_model(segments: usize, damped: bool) -> Model {
    let mesh = SphereMesh {
        inner_radius_m: 0.95,
        outer_radius_m: 1.0,
        circumferential_elements: segments,
        thickness_elements: 1,
        centre_z_m: 0.0,
    }
    .generate()
    .unwrap();
    let mut mat = Material::isotropic("shell", 5e9, 0.3, 1200.0);
    if damped {
        mat = mat.with_rayleigh(20.0, 2e-6);
    }
    let mut spec = ModelSpec::new(mesh, vec![mat]);
    spec.wetted_group = Some("outer".into());
    Model::new(spec).unwrap()
}

/// A clamped plate wetted on top: the axis node's u_r and the clamped rim are constrained.
fn plate_model() -> Model {
    let mesh = PlateMesh::simple(0.5, 0.01, 12, 2).generate().unwrap();
    let mat = Material::isotropic("steel", 200e9, 0.3, 7850.0).with_rayleigh(0.0, 1e-6);
    let mut spec = ModelSpec::new(mesh, vec![mat]);
    spec.supports = vec![Support::clamp("edge")];
    spec.wetted_group = Some("top".into());
    Model::new(spec).unwrap()
}

/// A plate with a rigid rim (one shared axial DOF for the rim's nodes, radial fixed), free
/// to translate: wetted nodes whose DOFs are tied.
fn rim_plate_model() -> Model {
    let mut pm = PlateMesh::simple(0.5, 0.01, 10, 2);
    pm.rigid_outer_radius_m = Some(0.6);
    pm.rigid_radial_elements = 2;
    let mesh = pm.generate().unwrap();
    let mat = Material::isotropic("steel", 200e9, 0.3, 7850.0).with_rayleigh(5.0, 1e-6);
    let rim = Material::isotropic("rim", 200e9, 0.3, 7850.0);
    let mut spec = ModelSpec::new(mesh, vec![mat, rim]);
    spec.rigid_regions = vec!["rigid".into()];
    spec.wetted_group = Some("top".into());
    Model::new(spec).unwrap()
}

fn wetted_count(model: &Model) -> usize {
    model.wetted.nodes_rz_m.len()
}

/// Outward unit normal at each wetted node (average of its edges' normals).
fn nodal_normals(model: &Model) -> Vec<[f64; 2]> {
    let w = &model.wetted;
    let mut n = vec![[0.0; 2]; w.nodes_rz_m.len()];
    for &[a, b] in &w.edges {
        let (pa, pb) = (w.nodes_rz_m[a], w.nodes_rz_m[b]);
        let e = [-(pb[1] - pa[1]), pb[0] - pa[0]];
        for k in 0..2 {
            n[a][k] += e[k];
            n[b][k] += e[k];
        }
    }
    for v in &mut n {
        let l = (v[0] * v[0] + v[1] * v[1]).sqrt();
        v[0] /= l;
        v[1] /= l;
    }
    n
}

/// A general operator: a local normal added mass plus a smooth non-local, non-symmetric part
/// (Pa per m/s^2; the pressure rises where the wall accelerates into the liquid).
fn general_operator(model: &Model, mu: f64, skew: f64) -> Vec<f64> {
    let n = wetted_count(model);
    let x = &model.wetted.nodes_rz_m;
    let nn = nodal_normals(model);
    let mut s = vec![0.0; 2 * n * n];
    for i in 0..n {
        for j in 0..n {
            let d = ((x[i][0] - x[j][0]).powi(2) + (x[i][1] - x[j][1]).powi(2)).sqrt();
            let w = if i == j { 1.0 } else { 0.0 }
                + skew * (1.0 + 0.5 * j as f64 / n as f64) * (-3.0 * d).exp();
            for k in 0..2 {
                s[i * 2 * n + 2 * j + k] = -mu * w * nn[j][k];
            }
        }
    }
    s
}

/// `L[q][i]`: force on equation q per unit pressure at wetted node i (the model's load).
fn load_columns(model: &Model) -> Vec<Vec<f64>> {
    let n = wetted_count(model);
    let base = model.load(&vec![0.0; n]).unwrap();
    (0..n)
        .map(|i| {
            let mut p = vec![0.0; n];
            p[i] = 1.0;
            let f = model.load(&p).unwrap();
            f.iter().zip(&base).map(|(a, b)| a - b).collect()
        })
        .collect()
}

/// An operator with a symmetric (positive semi-definite) added mass `M_a = L D L'`:
/// `S[i][(j, k)] = d L[eq(j, k)][i]` (0 on a fixed DOF).
fn symmetric_operator(model: &Model, d: f64) -> Vec<f64> {
    let n = wetted_count(model);
    let cols = load_columns(model);
    let mut s = vec![0.0; 2 * n * n];
    for (j, &node) in model.wetted.structure_nodes.iter().enumerate() {
        for k in 0..2 {
            if let Some(q) = model.dof_equation[2 * node + k] {
                for i in 0..n {
                    s[i * 2 * n + 2 * j + k] = d * cols[i][q];
                }
            }
        }
    }
    s
}

/// Non-uniform wetted pressures varying in time.
fn pressures(model: &Model, t: f64, iteration: usize) -> Vec<f64> {
    model
        .wetted
        .nodes_rz_m
        .iter()
        .map(|x| {
            1e5 + 3e4 * (1.0 + x[1]) * (t / 4e-4).min(1.0) * (1.0 + 0.3 * x[0])
                + 500.0 * iteration as f64
        })
        .collect()
}

fn solver(model: Model, scheme: TimeScheme) -> TransientSolver {
    let n = wetted_count(&model);
    TransientSolver::new(model, scheme, &vec![0.0; n], InitialState::Rest).unwrap()
}

fn flat(v: &[[f64; 2]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

/// max |a - b| / max(|a|, |b|)
fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = a
        .iter()
        .chain(b)
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// `loads - S a` (a: the wetted accelerations, node-major (r, z)).
fn true_loads(loads: &[f64], s: &[f64], a: &[f64]) -> Vec<f64> {
    let n = loads.len();
    (0..n)
        .map(|i| loads[i] - (0..2 * n).map(|c| s[i * 2 * n + c] * a[c]).sum::<f64>())
        .collect()
}

/// Checks the relative difference and returns it.
fn check_close(what: &str, a: &[f64], b: &[f64], tol: f64) -> f64 {
    let d = rel_diff(a, b);
    assert!(
        d < tol,
        "{what}: relative difference {d:e} (tolerance {tol:e})"
    );
    d
}

#[test]
fn added_mass_is_the_load_of_the_operator_and_respects_constraints() {
    let model = plate_model();
    let n = wetted_count(&model);
    let s = general_operator(&model, 800.0, 0.4);
    let ma = model.added_mass(&s).unwrap();
    // only free DOFs of wetted nodes, no fixed one
    assert_eq!(ma.equations, model.wetted_equations());
    assert!(
        ma.equations.len() < 2 * n,
        "the axis and the clamped rim are constrained"
    );
    // M_a x is minus the load of the pressures S P x for any equation vector x
    let x: Vec<f64> = (0..model.equations())
        .map(|q| (q as f64 * 0.37).sin())
        .collect();
    let a = flat(&model.probe(&x, &model.wetted.structure_nodes));
    let zero = vec![0.0; n];
    let sa: Vec<f64> = true_loads(&zero, &s, &a);
    let base = model.load(&zero).unwrap();
    let f = model.load(&sa).unwrap();
    let mut mx = vec![0.0; model.equations()];
    ma.mul_add(1.0, &x, &mut mx);
    let want: Vec<f64> = f.iter().zip(&base).map(|(f, b)| -(f - b)).collect();
    check_close("M_a x = -L (-S P x)", &mx, &want, 1e-13);
    // malformed operators are refused with the expected size
    let e = model.added_mass(&s[1..]).unwrap_err();
    assert!(matches!(e, StructError::AddedMass(_)), "{e}");
    assert!(e.to_string().contains(&format!("{n} wetted nodes")), "{e}");
    let mut bad = s.clone();
    bad[7] = f64::NAN;
    let e = model.added_mass(&bad).unwrap_err();
    assert!(e.to_string().contains("entry 7"), "{e}");
    // a non-symmetric added mass is not a mass matrix
    let mut m2 = plate_model();
    let e = m2.augment_mass(&ma).unwrap_err();
    assert!(e.to_string().contains("symmetric"), "{e}");
}

/// Test 1: the operator's step equals the step of the explicitly augmented mass matrix.
#[test]
fn operator_step_equals_the_mass_augmented_model() {
    type Builder = (&'static str, fn() -> Model);
    let builders: [Builder; 2] = [
        ("free damped sphere", || sphere_model(16, true)),
        ("clamped plate", plate_model),
    ];
    for (name, build) in builders {
        let model = build();
        let max_diag = |ma: &AddedMass| {
            (0..ma.equations.len())
                .map(|i| ma.block[(i, i)])
                .fold(0.0f64, f64::max)
        };
        // an added mass twice the model's largest diagonal mass
        let m_diag = (0..model.equations())
            .map(|q| model.mass[model.pattern.diagonal_position(q)])
            .fold(0.0f64, f64::max);
        let d =
            2.0 * m_diag / max_diag(&model.added_mass(&symmetric_operator(&model, 1.0)).unwrap());
        let s = symmetric_operator(&model, d);
        let ma: AddedMass = model.added_mass(&s).unwrap();
        let a_diag = max_diag(&ma);
        println!("{name}: max diagonal mass {m_diag:.3e} kg, added {a_diag:.3e} kg");
        let mut augmented = build();
        augmented.augment_mass(&ma).unwrap();
        assert!(augmented.pattern.nnz() > model.pattern.nnz());
        let n = wetted_count(&model);
        let mut with_op = solver(model, TimeScheme::AverageAcceleration);
        let mut reference = solver(augmented, TimeScheme::AverageAcceleration);
        let m0 = build();
        let q0 = pressures(&m0, 0.0, 0);
        with_op
            .set_initial_loads_with_added_mass(0.0, &q0, Some(&s))
            .unwrap();
        reference.set_initial_loads(0.0, &q0).unwrap();
        check_close(
            &format!("{name}: initial acceleration"),
            &with_op.kinematics().a,
            &reference.kinematics().a,
            1e-11,
        );
        let mut t = 0.0;
        let mut worst = 0.0f64;
        for k in 0..12 {
            let dt = if k < 5 { 2e-5 } else { 3.5e-5 };
            t += dt;
            let q = pressures(&m0, t, 0);
            with_op.advance_with_added_mass(dt, &q, Some(&s)).unwrap();
            reference.advance(dt, &q).unwrap();
            let (a, b) = (with_op.kinematics(), reference.kinematics());
            for (what, x, y) in [("u", &a.u, &b.u), ("v", &a.v, &b.v), ("a", &a.a, &b.a)] {
                worst = worst.max(check_close(
                    &format!("{name}: step {k} {what}"),
                    x,
                    y,
                    1e-10,
                ));
            }
        }
        assert_eq!(n, wetted_count(with_op.model()));
        // the operator was formed once; the capacitance once per dt
        assert_eq!(with_op.added_mass_updates(), 1, "{name}");
        assert_eq!(with_op.added_mass_factorisations(), 2, "{name}");
        let uz: f64 = with_op
            .kinematics()
            .u
            .iter()
            .fold(0.0, |m, x| m.max(x.abs()));
        println!(
            "{name}: 12 steps equal to the augmented model (largest relative difference \
             {worst:.1e}); max |u| {uz:.3e} m"
        );
        assert!(uz > 1e-8);
    }
}

/// Test 2: the step with operator S under loads q is the step without operator under
/// q - S a, a its own end accelerations (the coupling's fixed point), every scheme.
#[test]
fn operator_step_is_the_step_under_loads_minus_s_a() {
    type Builder = (&'static str, fn() -> Model, f64);
    let builders: [Builder; 3] = [
        ("free damped sphere", || sphere_model(16, true), 1e3),
        ("clamped plate", plate_model, 3e3),
        ("free plate with a rigid rim", rim_plate_model, 3e3),
    ];
    for scheme in SCHEMES {
        for (name, build, mu) in builders {
            let model = build();
            let s_a = general_operator(&model, mu, 0.4);
            let s_b = general_operator(&model, 1.3 * mu, 0.7);
            let m0 = plate_or_sphere_loads(&model);
            let mut st = solver(model, scheme);
            let q0 = m0(0.0, 0);
            st.set_initial_loads_with_added_mass(0.0, &q0, Some(&s_a))
                .unwrap();
            // the initial acceleration is the one of the loads q0 - S a0
            let a0 = flat(&st.wetted_state().acceleration_m_s2);
            let mut plain = solver(build(), scheme);
            plain
                .set_initial_loads(0.0, &true_loads(&q0, &s_a, &a0))
                .unwrap();
            check_close(
                &format!("{scheme:?} {name}: initial acceleration"),
                &st.kinematics().a,
                &plain.kinematics().a,
                1e-11,
            );
            let mut t = 0.0;
            let mut peak = 0.0f64;
            let mut worst = 0.0f64;
            for k in 0..10 {
                let dt = [2e-5, 2e-5, 3e-5, 1.5e-5][k % 4];
                let s = if k < 5 { &s_a } else { &s_b };
                st.checkpoint();
                let q = m0(t + dt, k % 2);
                let end = st.advance_with_added_mass(dt, &q, Some(s)).unwrap();
                let with_op = st.kinematics().clone();
                let energy = st.energy();
                st.restore().unwrap();
                let a = flat(&end.acceleration_m_s2);
                let again = st.advance(dt, &true_loads(&q, s, &a)).unwrap();
                let without = st.kinematics();
                let what = format!("{scheme:?} {name}: step {k}");
                worst = worst.max(check_close(
                    &format!("{what} u"),
                    &with_op.u,
                    &without.u,
                    1e-10,
                ));
                worst = worst.max(check_close(
                    &format!("{what} v"),
                    &with_op.v,
                    &without.v,
                    1e-10,
                ));
                worst = worst.max(check_close(
                    &format!("{what} a"),
                    &with_op.a,
                    &without.a,
                    1e-10,
                ));
                check_close(
                    &format!("{what} wetted a"),
                    &a,
                    &flat(&again.acceleration_m_s2),
                    1e-10,
                );
                // the stored end force is the true one: the energies agree too
                let e2 = st.energy();
                assert!(
                    (energy.external_work_j - e2.external_work_j).abs()
                        <= 1e-9 * energy.external_work_j.abs().max(1e-30),
                    "{what}: external work {} vs {}",
                    energy.external_work_j,
                    e2.external_work_j
                );
                peak = peak.max(a.iter().fold(0.0f64, |m, x| m.max(x.abs())));
                t += dt;
            }
            // the operator changed once: two added masses formed
            assert_eq!(st.added_mass_updates(), 2, "{scheme:?} {name}");
            println!(
                "{scheme:?} {name}: 10 steps at the fixed point (largest relative difference \
                 {worst:.1e}), peak |a| {peak:.3e} m/s^2"
            );
        }
    }
}

fn plate_or_sphere_loads(model: &Model) -> impl Fn(f64, usize) -> Vec<f64> {
    let nodes = model.wetted.nodes_rz_m.clone();
    move |t, it| {
        nodes
            .iter()
            .map(|x| {
                1e5 + 3e4 * (1.0 + x[1]) * (t / 4e-4).min(1.0) * (1.0 + 0.3 * x[0])
                    + 500.0 * it as f64
            })
            .collect()
    }
}

/// Test 3: the capability is announced and requests with the flag (initial loads,
/// checkpoint, restore, converged) go through the protocol, equal to the direct calls.
#[test]
fn fe_server_takes_the_operator_through_local_transport() {
    let scheme = TimeScheme::GeneralizedAlpha { rho_inf: 0.9 };
    let model = sphere_model(16, true);
    let n = wetted_count(&model);
    let s = general_operator(&model, 1e3, 0.4);
    let loads = plate_or_sphere_loads(&model);
    let server = FeServer::new(solver(model, scheme));
    let mut client = Client::connect(
        LocalTransport::new(server).unwrap(),
        &ClientExpectations {
            nodes: Some(n),
            geometry: Some(GeometryKind::Axisymmetric),
        },
    )
    .unwrap();
    let hs = client.handshake().clone();
    assert!(hs.has_capability(CAP_ADDED_MASS));
    assert!(hs.has_capability(protocol::CAP_ACCELERATIONS));
    let payload = |q: &[f64]| -> Vec<f64> { q.iter().chain(&s).copied().collect() };
    let mut direct = solver(sphere_model(16, true), scheme);
    // initial loads with the operator
    let q0 = loads(0.0, 0);
    let first = client
        .step(&StepRequest {
            step: 0,
            time: 0.0,
            dt: 1.0,
            iteration: 0,
            flags: StepFlags::INITIAL_LOADS | StepFlags::ADDED_MASS,
            load_kind: LoadKind::Pressure,
            loads: &payload(&q0),
        })
        .unwrap();
    direct
        .set_initial_loads_with_added_mass(0.0, &q0, Some(&s))
        .unwrap();
    assert_eq!(
        first.accelerations.as_deref().unwrap(),
        flat(&direct.wetted_state().acceleration_m_s2).as_slice()
    );
    let mut t = 0.0;
    for k in 0..6u64 {
        let dt = if k < 3 { 2e-5 } else { 3e-5 };
        let mut last = None;
        direct.checkpoint();
        for it in 0..3u32 {
            let flags = StepFlags::ADDED_MASS
                | if it == 0 {
                    StepFlags::WRITE_CHECKPOINT
                        | if k > 0 {
                            StepFlags::CONVERGED
                        } else {
                            StepFlags::NONE
                        }
                } else {
                    StepFlags::RESTORE_CHECKPOINT
                };
            let q = loads(t + dt, it as usize);
            let r = client
                .step(&StepRequest {
                    step: k,
                    time: t,
                    dt,
                    iteration: it,
                    flags,
                    load_kind: LoadKind::Pressure,
                    loads: &payload(&q),
                })
                .unwrap();
            if it > 0 {
                direct.restore().unwrap();
            }
            let d = direct.advance_with_added_mass(dt, &q, Some(&s)).unwrap();
            assert_eq!(r.displacements, flat(&d.displacement_m), "step {k} it {it}");
            assert_eq!(r.velocities, flat(&d.velocity_m_s), "step {k} it {it}");
            assert_eq!(
                r.accelerations.as_deref().unwrap(),
                flat(&d.acceleration_m_s2).as_slice(),
                "step {k} it {it}"
            );
            last = Some(r);
        }
        assert!(last.unwrap().displacements.iter().any(|&u| u != 0.0));
        t += dt;
    }
    // a request without the flag still works (no operator kept from the earlier ones)
    let q = loads(t + 2e-5, 0);
    let r = client
        .step(&StepRequest {
            step: 6,
            time: t,
            dt: 2e-5,
            iteration: 0,
            flags: StepFlags::CONVERGED | StepFlags::WRITE_CHECKPOINT,
            load_kind: LoadKind::Pressure,
            loads: &q,
        })
        .unwrap();
    let d = direct.advance(2e-5, &q).unwrap();
    assert_eq!(r.displacements, flat(&d.displacement_m));
    // a malformed operator is refused by the protocol layer (length) before the solver
    let e = client
        .step(&StepRequest {
            step: 7,
            time: t + 2e-5,
            dt: 2e-5,
            iteration: 0,
            flags: StepFlags::ADDED_MASS,
            load_kind: LoadKind::Pressure,
            loads: &payload(&q)[1..],
        })
        .unwrap_err();
    assert!(e.to_string().contains("added-mass operator"), "{e}");
    client.shutdown().unwrap();
}

/// Test 4: the cost at the coupled flexible sphere's size (64 segments, 65 wetted nodes).
#[test]
fn cost_at_the_flexible_sphere_size() {
    let model = sphere_model(64, false);
    let n = wetted_count(&model);
    assert_eq!(n, 65);
    let neq = model.equations();
    let s = general_operator(&model, 1e3, 0.4);
    let loads = plate_or_sphere_loads(&model);
    let mut st = solver(model, TimeScheme::AverageAcceleration);
    let mut plain = solver(sphere_model(64, false), TimeScheme::AverageAcceleration);
    st.set_initial_loads_with_added_mass(0.0, &loads(0.0, 0), Some(&s))
        .unwrap();
    plain.set_initial_loads(0.0, &loads(0.0, 0)).unwrap();
    let time = |f: &mut dyn FnMut()| {
        let t0 = Instant::now();
        f();
        t0.elapsed().as_secs_f64()
    };
    let mut t = 0.0;
    let (mut new_dt, mut same, mut new_op, mut base_new_dt, mut base_same) =
        (0.0, 0.0, 0.0, 0.0, 0.0);
    let reps = 10;
    for k in 0..reps {
        let dt = 1e-5 * (1.0 + 0.01 * k as f64);
        let q = loads(t + dt, 0);
        // new dt: sparse refactorisation, B^-1 E columns, capacitance LU
        st.checkpoint();
        new_dt += time(&mut || {
            st.advance_with_added_mass(dt, &q, Some(&s)).unwrap();
        });
        // same dt and operator (a repeated coupling iteration): cached
        st.restore().unwrap();
        same += time(&mut || {
            st.advance_with_added_mass(dt, &q, Some(&s)).unwrap();
        });
        // same dt, a new operator (a new window with the same dt): operator + capacitance
        let s2: Vec<f64> = s
            .iter()
            .map(|x| x * (1.0 + 1e-3 * (k + 1) as f64))
            .collect();
        st.restore().unwrap();
        new_op += time(&mut || {
            st.advance_with_added_mass(dt, &q, Some(&s2)).unwrap();
        });
        st.restore().unwrap();
        st.advance_with_added_mass(dt, &q, Some(&s)).unwrap();
        plain.checkpoint();
        base_new_dt += time(&mut || {
            plain.advance(dt, &q).unwrap();
        });
        plain.restore().unwrap();
        base_same += time(&mut || {
            plain.advance(dt, &q).unwrap();
        });
        t += dt;
    }
    let ms = |x: f64| 1e3 * x / reps as f64;
    println!(
        "65 wetted nodes, {neq} equations, {} wetted equations: step with operator {:.3} ms \
         (new dt), {:.3} ms (cached), {:.3} ms (new operator); without operator {:.3} ms \
         (new dt), {:.3} ms (cached)",
        st.model().wetted_equations().len(),
        ms(new_dt),
        ms(same),
        ms(new_op),
        ms(base_new_dt),
        ms(base_same)
    );
}
