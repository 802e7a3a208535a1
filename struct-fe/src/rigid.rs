//! A rigid body with six degrees of freedom under the wetted-surface pressures, gravity and
//! its own inertia, integrated so that the quadratic invariants of free motion are kept:
//! translation by the trapezoidal rule (Newmark average acceleration), rotation by the implicit
//! midpoint rule on Euler's equations with the Cayley update of the attitude. With no load the
//! kinetic energy and the world angular momentum are conserved to round-off (both are quadratic
//! invariants of the midpoint rule), and the attitude stays orthogonal.
//!
//! Everything is SI. The wetted surface is either an axisymmetric meridian (r, z) whose axis is
//! the body's z axis (only the axial translation can then be free) or a 3D mesh of triangles
//! and quadrilaterals. Pressures act along minus the outward normal (towards the body).

use std::f64::consts::PI;

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn mat_vec(m: &M3, v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
fn mat_t_vec(m: &M3, v: V3) -> V3 {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}
fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}
/// Solves the 3x3 system m x = b by Cramer's rule (m symmetric positive definite here).
fn solve3(m: &M3, b: V3) -> V3 {
    let det = dot(m[0], cross(m[1], m[2]));
    let cols = |j: usize| [m[0][j], m[1][j], m[2][j]];
    let (c0, c1, c2) = (cols(0), cols(1), cols(2));
    [
        dot(b, cross(c1, c2)) / det,
        dot(c0, cross(b, c2)) / det,
        dot(c0, cross(c1, b)) / det,
    ]
}

/// Symmetric (to 1e-12 of the largest entry) with positive leading principal minors.
pub fn is_symmetric_positive_definite(m: &M3) -> bool {
    let big = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if !(big.is_finite() && big > 0.0) {
        return false;
    }
    for i in 0..3 {
        for j in 0..i {
            if (m[i][j] - m[j][i]).abs() > 1e-12 * big {
                return false;
            }
        }
    }
    let d1 = m[0][0];
    let d2 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let d3 = dot(m[0], cross(m[1], m[2]));
    d1 > 0.0 && d2 > 0.0 && d3 > 0.0
}

/// Cayley transform of the rotation vector w: (I - W/2)^-1 (I + W/2), W = hat(w).
fn cayley(w: V3) -> M3 {
    let (x, y, z) = (w[0] / 2.0, w[1] / 2.0, w[2] / 2.0);
    let d = 1.0 + x * x + y * y + z * z;
    [
        [
            (1.0 + x * x - y * y - z * z) / d,
            2.0 * (x * y - z) / d,
            2.0 * (x * z + y) / d,
        ],
        [
            2.0 * (x * y + z) / d,
            (1.0 - x * x + y * y - z * z) / d,
            2.0 * (y * z - x) / d,
        ],
        [
            2.0 * (x * z - y) / d,
            2.0 * (y * z + x) / d,
            (1.0 - x * x - y * y + z * z) / d,
        ],
    ]
}

/// How a degree of freedom moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Dof {
    /// Free: moved by the loads.
    Free,
    /// Held at zero.
    Fixed,
    /// Velocity history (piecewise linear in time: `(time_s, velocity)` samples; m/s or rad/s).
    Prescribed(Vec<(f64, f64)>),
}

impl Dof {
    fn prescribed_velocity(samples: &[(f64, f64)], t: f64) -> f64 {
        match samples.iter().position(|&(ts, _)| ts > t) {
            None => samples.last().map(|s| s.1).unwrap_or(0.0),
            Some(0) => samples[0].1,
            Some(i) => {
                let ((t0, v0), (t1, v1)) = (samples[i - 1], samples[i]);
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            }
        }
    }

    /// Slope of the piecewise-linear velocity history just before `t` (the segment
    /// `t_{i-1} < t <= t_i`); 0 before the first and after the last sample.
    fn prescribed_acceleration(samples: &[(f64, f64)], t: f64) -> f64 {
        match samples.iter().position(|&(ts, _)| ts >= t) {
            None | Some(0) => 0.0,
            Some(i) => {
                let ((t0, v0), (t1, v1)) = (samples[i - 1], samples[i]);
                (v1 - v0) / (t1 - t0)
            }
        }
    }
}

/// The wetted surface of a rigid body, in the body's reference configuration.
#[derive(Clone, Debug, PartialEq)]
pub enum RigidSurface {
    /// Meridian nodes (r, z) from the top axis point to the bottom one (liquid outside).
    Axisymmetric {
        /// Node coordinates (r, z), m.
        nodes: Vec<[f64; 2]>,
    },
    /// 3D nodes with triangles and quadrilaterals, counter-clockwise seen from the liquid.
    Mesh {
        /// Node coordinates (x, y, z), m.
        nodes: Vec<V3>,
        /// Triangles as node indices.
        triangles: Vec<[usize; 3]>,
        /// Quadrilaterals as node indices.
        quads: Vec<[usize; 4]>,
    },
}

impl RigidSurface {
    /// Number of wetted nodes.
    pub fn node_count(&self) -> usize {
        match self {
            RigidSurface::Axisymmetric { nodes } => nodes.len(),
            RigidSurface::Mesh { nodes, .. } => nodes.len(),
        }
    }

    /// Position of node j in the reference configuration (an axisymmetric node (r, z) is the
    /// point (r, 0, z)).
    pub fn reference_position(&self, j: usize) -> V3 {
        match self {
            RigidSurface::Axisymmetric { nodes } => [nodes[j][0], 0.0, nodes[j][1]],
            RigidSurface::Mesh { nodes, .. } => nodes[j],
        }
    }

    /// Volume enclosed (divergence theorem on the facets / Pappus on the meridian).
    pub fn volume(&self) -> f64 {
        match self {
            RigidSurface::Axisymmetric { nodes } => nodes
                .windows(2)
                .map(|w| {
                    let ([r1, z1], [r2, z2]) = (w[0], w[1]);
                    -PI * (z2 - z1) * (r1 * r1 + r1 * r2 + r2 * r2) / 3.0
                })
                .sum(),
            RigidSurface::Mesh {
                nodes,
                triangles,
                quads,
            } => {
                let tri = |a: V3, b: V3, c: V3| dot(a, cross(b, c)) / 6.0;
                triangles
                    .iter()
                    .map(|t| tri(nodes[t[0]], nodes[t[1]], nodes[t[2]]))
                    .sum::<f64>()
                    + quads
                        .iter()
                        .map(|q| {
                            tri(nodes[q[0]], nodes[q[1]], nodes[q[2]])
                                + tri(nodes[q[0]], nodes[q[2]], nodes[q[3]])
                        })
                        .sum::<f64>()
            }
        }
    }

    /// Force and moment about `centre` (reference frame) of nodal pressures varying linearly
    /// over each facet / segment: F = -int p n dA.
    pub fn load(&self, pressures: &[f64], centre: V3) -> (V3, V3) {
        match self {
            RigidSurface::Axisymmetric { nodes } => {
                // F_z = -2 pi int p r dr along the meridian (n_z ds = dr); exact for linear p, r
                let fz: f64 = nodes
                    .windows(2)
                    .zip(pressures.windows(2))
                    .map(|(w, p)| {
                        let (r1, r2) = (w[0][0], w[1][0]);
                        -2.0 * PI
                            * (r2 - r1)
                            * (p[0] * r1 / 3.0 + (p[0] * r2 + p[1] * r1) / 6.0 + p[1] * r2 / 3.0)
                    })
                    .sum();
                ([0.0, 0.0, fz], [0.0; 3])
            }
            RigidSurface::Mesh {
                nodes,
                triangles,
                quads,
            } => {
                let mut f = [0.0; 3];
                let mut m = [0.0; 3];
                let mut tri = |a: usize, b: usize, c: usize| {
                    let (xa, xb, xc) = (nodes[a], nodes[b], nodes[c]);
                    let area_n = scale(cross(sub(xb, xa), sub(xc, xa)), 0.5);
                    // edge-midpoint rule: exact for the quadratic p x
                    for (i, j) in [(a, b), (b, c), (c, a)] {
                        let x = scale(add(nodes[i], nodes[j]), 0.5);
                        let p = 0.5 * (pressures[i] + pressures[j]);
                        let df = scale(area_n, -p / 3.0);
                        f = add(f, df);
                        m = add(m, cross(sub(x, centre), df));
                    }
                };
                for t in triangles {
                    tri(t[0], t[1], t[2]);
                }
                for q in quads {
                    tri(q[0], q[1], q[2]);
                    tri(q[0], q[2], q[3]);
                }
                (f, m)
            }
        }
    }
}

/// Mass properties and constraints.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidBodySpec {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the reference configuration, m.
    pub centre_of_mass_m: V3,
    /// Inertia tensor about the centre of mass, body axes, kg m^2.
    pub inertia_kg_m2: M3,
    /// Gravitational acceleration vector, m/s^2 (e.g. [0, 0, -9.81]).
    pub gravity_m_s2: V3,
    /// x, y, z translation, then rotation about x, y, z (body axes).
    pub dofs: [Dof; 6],
    /// The wetted surface.
    pub surface: RigidSurface,
}

/// The state of the body.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidState {
    /// Time, s.
    pub time_s: f64,
    /// Displacement of the centre of mass, m.
    pub displacement_m: V3,
    /// Velocity of the centre of mass, m/s.
    pub velocity_m_s: V3,
    /// Attitude: body to world.
    pub rotation: M3,
    /// Angular velocity in body axes, rad/s.
    pub angular_velocity: V3,
    /// Force and moment (world axes, about the centre of mass) of the last loads.
    pub force_n: V3,
    /// Moment of the last loads about the centre of mass, N m.
    pub moment_n_m: V3,
}

/// Errors of the rigid-body solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigidError {
    /// A specification out of range (mass, inertia, a prescribed history).
    #[error("rigid body: {0}")]
    Invalid(String),
    /// Loads that do not match the wetted nodes.
    #[error("rigid body: {given} pressures for {expected} wetted nodes")]
    LoadSize {
        /// Pressures given.
        given: usize,
        /// Wetted nodes.
        expected: usize,
    },
    /// The state became NaN or infinite, at this time (s).
    #[error("rigid body: non-finite state at t = {0} s")]
    NotFinite(f64),
}

/// A rigid body under surface pressures.
#[derive(Clone, Debug)]
pub struct RigidBody {
    /// Mass properties, constraints and wetted surface.
    pub spec: RigidBodySpec,
    /// The current state.
    pub state: RigidState,
    saved: Option<RigidState>,
}

impl RigidBody {
    /// A body at rest in its reference configuration; the specification is checked.
    pub fn new(spec: RigidBodySpec) -> Result<Self, RigidError> {
        if !(spec.mass_kg.is_finite() && spec.mass_kg > 0.0) {
            return Err(RigidError::Invalid(format!(
                "mass must be positive (got {})",
                spec.mass_kg
            )));
        }
        if !is_symmetric_positive_definite(&spec.inertia_kg_m2) {
            return Err(RigidError::Invalid(
                "the inertia tensor must be symmetric positive definite".into(),
            ));
        }
        if matches!(spec.surface, RigidSurface::Axisymmetric { .. })
            && [0usize, 1, 3, 4, 5]
                .iter()
                .any(|&d| spec.dofs[d] != Dof::Fixed)
        {
            return Err(RigidError::Invalid(
                "an axisymmetric body can only translate along its axis: fix the other five DOFs"
                    .into(),
            ));
        }
        let state = RigidState {
            time_s: 0.0,
            displacement_m: [0.0; 3],
            velocity_m_s: [0.0; 3],
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            angular_velocity: [0.0; 3],
            force_n: [0.0; 3],
            moment_n_m: [0.0; 3],
        };
        Ok(RigidBody {
            spec,
            state,
            saved: None,
        })
    }

    /// Sets the initial velocities (world, m/s) and angular velocity (body axes, rad/s).
    pub fn with_velocity(mut self, v: V3, omega: V3) -> Self {
        self.state.velocity_m_s = v;
        self.state.angular_velocity = omega;
        self
    }

    /// Kinetic energy, J.
    pub fn kinetic_energy(&self) -> f64 {
        let s = &self.state;
        let w = s.angular_velocity;
        0.5 * self.spec.mass_kg * dot(s.velocity_m_s, s.velocity_m_s)
            + 0.5 * dot(w, mat_vec(&self.spec.inertia_kg_m2, w))
    }

    /// Angular momentum about the centre of mass in world axes.
    pub fn angular_momentum(&self) -> V3 {
        mat_vec(
            &self.state.rotation,
            mat_vec(&self.spec.inertia_kg_m2, self.state.angular_velocity),
        )
    }

    /// World position of wetted node j.
    pub fn node_position(&self, j: usize) -> V3 {
        let x = self.spec.surface.reference_position(j);
        let c = self.spec.centre_of_mass_m;
        add(
            add(c, self.state.displacement_m),
            mat_vec(&self.state.rotation, sub(x, c)),
        )
    }

    /// World velocity of wetted node j.
    pub fn node_velocity(&self, j: usize) -> V3 {
        let s = &self.state;
        let arm = sub(
            self.node_position(j),
            add(self.spec.centre_of_mass_m, s.displacement_m),
        );
        add(
            s.velocity_m_s,
            cross(mat_vec(&s.rotation, s.angular_velocity), arm),
        )
    }

    /// Accelerations of the current state from the equations of motion: the centre of mass's
    /// (world, m/s^2) and the angular acceleration (body axes, rad/s^2). Free translations:
    /// `F / m + g` with the last loads (the end-of-step acceleration of the trapezoidal rule,
    /// so `v1 = v0 + dt (a0 + a1) / 2` holds for them); free rotations: Euler's equations
    /// `I w' = tau - w x I w` at the current state (the midpoint rule defines no end-of-step
    /// angular acceleration of its own); fixed DOFs: 0; prescribed DOFs: the slope of the
    /// velocity history just before the current time.
    pub fn accelerations(&self) -> (V3, V3) {
        let s = &self.state;
        let m = self.spec.mass_kg;
        let mut a = add(scale(s.force_n, 1.0 / m), self.spec.gravity_m_s2);
        let inertia = &self.spec.inertia_kg_m2;
        let w = s.angular_velocity;
        let tau = mat_t_vec(&s.rotation, s.moment_n_m);
        let mut alpha = solve3(inertia, sub(tau, cross(w, mat_vec(inertia, w))));
        for d in 0..6 {
            let x = if d < 3 { &mut a[d] } else { &mut alpha[d - 3] };
            match &self.spec.dofs[d] {
                Dof::Free => {}
                Dof::Fixed => *x = 0.0,
                Dof::Prescribed(samples) => *x = Dof::prescribed_acceleration(samples, s.time_s),
            }
        }
        (a, alpha)
    }

    /// World acceleration of wetted node j (see [`RigidBody::accelerations`]).
    pub fn node_acceleration(&self, j: usize) -> V3 {
        let s = &self.state;
        let (a, alpha) = self.accelerations();
        let arm = sub(
            self.node_position(j),
            add(self.spec.centre_of_mass_m, s.displacement_m),
        );
        let w = mat_vec(&s.rotation, s.angular_velocity);
        let alpha_w = mat_vec(&s.rotation, alpha);
        add(add(a, cross(alpha_w, arm)), cross(w, cross(w, arm)))
    }

    /// Force and moment (world, about the centre of mass) of nodal pressures on the surface in
    /// its current attitude.
    pub fn surface_load(&self, pressures: &[f64]) -> Result<(V3, V3), RigidError> {
        let n = self.spec.surface.node_count();
        if pressures.len() != n {
            return Err(RigidError::LoadSize {
                given: pressures.len(),
                expected: n,
            });
        }
        let (f_ref, m_ref) = self
            .spec
            .surface
            .load(pressures, self.spec.centre_of_mass_m);
        let r = &self.state.rotation;
        Ok((mat_vec(r, f_ref), mat_vec(r, m_ref)))
    }

    /// Advances by dt with the pressures at the end of the step (the loads at the start are
    /// those of the previous step). The loads are integrated over the attitude at the start
    /// of the step.
    pub fn advance(&mut self, dt: f64, pressures_end: &[f64]) -> Result<(), RigidError> {
        self.advance_with_added_mass(dt, pressures_end, None)
    }

    /// Translational added mass (world, kg) of the liquid's added-mass operator `s` on the
    /// wetted surface (`n` rows by `n d` columns, row-major, Pa per m/s^2; the pressures are
    /// `p - s a` for nodal accelerations `a`): column `d` is the force of the pressures `s e_d`,
    /// `e_d` a unit acceleration of every wetted node along world axis `d`, in the current
    /// attitude. An axisymmetric surface has only the axial entry.
    pub fn added_mass_matrix(&self, s: &[f64]) -> Result<M3, RigidError> {
        let n = self.spec.surface.node_count();
        let dim = match self.spec.surface {
            RigidSurface::Axisymmetric { .. } => 2,
            RigidSurface::Mesh { .. } => 3,
        };
        if s.len() != n * n * dim {
            return Err(RigidError::Invalid(format!(
                "added-mass operator of {} values for {n} wetted nodes ({} expected)",
                s.len(),
                n * n * dim
            )));
        }
        let mut out = [[0.0; 3]; 3];
        for d in 0..3 {
            let mut unit = [0.0; 3];
            unit[d] = 1.0;
            let (f, _) = self.surface_load(&self.operator_pressures(s, unit))?;
            for (row, fk) in out.iter_mut().zip(f) {
                row[d] = fk;
            }
        }
        Ok(out)
    }

    /// Translational accelerations at the end of a step with the true force `f_hat - m_add a`:
    /// free DOFs solve `(m I + M_ff) a_f = f_hat_f + m g_f - M_fc a_c`, constrained ones take
    /// their own acceleration (0 fixed, the history's slope prescribed).
    fn accelerations_with_added_mass(&self, f_hat: V3, m_add: &M3, t1: f64) -> V3 {
        let m = self.spec.mass_kg;
        let g = self.spec.gravity_m_s2;
        let mut a = [0.0; 3];
        let mut free = Vec::new();
        for d in 0..3 {
            match &self.spec.dofs[d] {
                Dof::Free => free.push(d),
                Dof::Fixed => a[d] = 0.0,
                Dof::Prescribed(samples) => a[d] = Dof::prescribed_acceleration(samples, t1),
            }
        }
        let mut mat = [[0.0; 3]; 3];
        let mut rhs = [0.0; 3];
        for d in 0..3 {
            mat[d][d] = 1.0;
        }
        for &i in &free {
            rhs[i] = f_hat[i] + m * g[i];
            for j in 0..3 {
                if free.contains(&j) {
                    mat[i][j] = m_add[i][j] + if i == j { m } else { 0.0 };
                } else {
                    rhs[i] -= m_add[i][j] * a[j];
                }
            }
        }
        let af = solve3(&mat, rhs);
        for &i in &free {
            a[i] = af[i];
        }
        a
    }

    /// [`RigidBody::advance`] with the loads `pressures_end - s a` where `s` is the liquid's
    /// added-mass operator (see [`RigidBody::added_mass_matrix`]) and `a` the end-of-step
    /// nodal accelerations: the translational added mass is taken into the step implicitly
    /// (the stored end-of-step force is the true one); rotation sees the operator's moment of
    /// the translational acceleration.
    pub fn advance_with_added_mass(
        &mut self,
        dt: f64,
        pressures_end: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<(), RigidError> {
        let (f_hat, m_hat) = self.surface_load(pressures_end)?;
        let s0 = self.state.clone();
        let m = self.spec.mass_kg;
        let g = self.spec.gravity_m_s2;
        let t1 = s0.time_s + dt;
        let (f1, m1, a1) = match added_mass {
            None => (f_hat, m_hat, add(scale(f_hat, 1.0 / m), g)),
            Some(s) => {
                let (f1, m1, _) = self.loads_with_added_mass(f_hat, m_hat, s, t1)?;
                (f1, m1, add(scale(f1, 1.0 / m), g))
            }
        };
        // translation: trapezoidal rule
        let a0 = add(scale(s0.force_n, 1.0 / m), g);
        let mut v1 = add(s0.velocity_m_s, scale(add(a0, a1), 0.5 * dt));
        for d in 0..3 {
            match &self.spec.dofs[d] {
                Dof::Free => {}
                Dof::Fixed => v1[d] = 0.0,
                Dof::Prescribed(samples) => v1[d] = Dof::prescribed_velocity(samples, t1),
            }
        }
        let x1 = add(s0.displacement_m, scale(add(s0.velocity_m_s, v1), 0.5 * dt));
        // rotation: implicit midpoint on Pi' = Pi x Omega + tau (body axes), by fixed point
        let inertia = &self.spec.inertia_kg_m2;
        let tau_mid = mat_t_vec(&s0.rotation, scale(add(s0.moment_n_m, m1), 0.5));
        let pi0 = mat_vec(inertia, s0.angular_velocity);
        let mut pi1 = pi0;
        for _ in 0..100 {
            let pim = scale(add(pi0, pi1), 0.5);
            let om = solve3(inertia, pim);
            let next = add(pi0, scale(add(cross(pim, om), tau_mid), dt));
            let change = sub(next, pi1);
            pi1 = next;
            if dot(change, change).sqrt() <= 1e-15 * (1.0 + dot(pi1, pi1).sqrt()) {
                break;
            }
        }
        let mut omega1 = solve3(inertia, pi1);
        for d in 0..3 {
            match &self.spec.dofs[3 + d] {
                Dof::Free => {}
                Dof::Fixed => omega1[d] = 0.0,
                Dof::Prescribed(samples) => omega1[d] = Dof::prescribed_velocity(samples, t1),
            }
        }
        let omega_mid = solve3(inertia, scale(add(pi0, mat_vec(inertia, omega1)), 0.5));
        let rotation = mat_mul(&s0.rotation, &cayley(scale(omega_mid, dt)));
        let state = RigidState {
            time_s: t1,
            displacement_m: x1,
            velocity_m_s: v1,
            rotation,
            angular_velocity: omega1,
            force_n: f1,
            moment_n_m: m1,
        };
        let finite = state
            .displacement_m
            .iter()
            .chain(&state.velocity_m_s)
            .chain(&state.angular_velocity)
            .all(|v| v.is_finite());
        if !finite {
            return Err(RigidError::NotFinite(t1));
        }
        self.state = state;
        Ok(())
    }

    /// Sets the loads at the current time (before the first step).
    pub fn set_initial_load(&mut self, pressures: &[f64]) -> Result<(), RigidError> {
        self.set_initial_load_with_added_mass(pressures, None)
    }

    /// [`RigidBody::set_initial_load`] with the loads `pressures - s a`: the initial
    /// translational acceleration is consistent with the added mass.
    pub fn set_initial_load_with_added_mass(
        &mut self,
        pressures: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<(), RigidError> {
        let (mut f, mut m) = self.surface_load(pressures)?;
        if let Some(s) = added_mass {
            (f, m, _) = self.loads_with_added_mass(f, m, s, self.state.time_s)?;
        }
        self.state.force_n = f;
        self.state.moment_n_m = m;
        Ok(())
    }

    /// The true force and moment at time `t` of the loads `p_hat - s a` whose `p_hat` part is
    /// (`f_hat`, `m_hat`), with the translational acceleration `a` they produce (solved with
    /// the added mass, see [`RigidBody::added_mass_matrix`]); returns (force, moment, a).
    fn loads_with_added_mass(
        &self,
        f_hat: V3,
        m_hat: V3,
        s: &[f64],
        t: f64,
    ) -> Result<(V3, V3, V3), RigidError> {
        let m_add = self.added_mass_matrix(s)?;
        let a = self.accelerations_with_added_mass(f_hat, &m_add, t);
        let (_, m_a) = self.surface_load(&self.operator_pressures(s, a))?;
        Ok((sub(f_hat, mat_vec(&m_add, a)), sub(m_hat, m_a), a))
    }

    /// The pressures `s a` of a uniform translational acceleration `a` (world) of every wetted
    /// node; an axisymmetric surface moves only with the axial component (its node component
    /// 1), a 3D mesh with all three. `s` has been checked to be `n` by `n d`.
    fn operator_pressures(&self, s: &[f64], a: V3) -> Vec<f64> {
        let n = self.spec.surface.node_count();
        let (dim, comps): (usize, Vec<(usize, f64)>) = match self.spec.surface {
            RigidSurface::Axisymmetric { .. } => (2, vec![(1, a[2])]),
            RigidSurface::Mesh { .. } => (3, vec![(0, a[0]), (1, a[1]), (2, a[2])]),
        };
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        comps
                            .iter()
                            .map(|&(c, ac)| s[i * n * dim + j * dim + c] * ac)
                            .sum::<f64>()
                    })
                    .sum()
            })
            .collect()
    }

    /// Saves the current state.
    pub fn checkpoint(&mut self) {
        self.saved = Some(self.state.clone());
    }

    /// Returns to the last saved state (none saved: stays where it is).
    pub fn restore(&mut self) {
        if let Some(s) = &self.saved {
            self.state = s.clone();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn top() -> RigidBody {
        let spec = RigidBodySpec {
            mass_kg: 1.0,
            centre_of_mass_m: [0.0; 3],
            inertia_kg_m2: [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]],
            gravity_m_s2: [0.0; 3],
            dofs: [
                Dof::Free,
                Dof::Free,
                Dof::Free,
                Dof::Free,
                Dof::Free,
                Dof::Free,
            ],
            surface: RigidSurface::Mesh {
                nodes: vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                triangles: vec![[0, 1, 2]],
                quads: vec![],
            },
        };
        RigidBody::new(spec)
            .unwrap()
            .with_velocity([0.0; 3], [1.0, 0.0, 1.0])
    }

    /// Torque-free asymmetric top, I = diag(1, 2, 3), omega0 = (1, 0, 1) rad/s: energy and
    /// angular momentum to 1e-10, omega(10 s) = (-0.921070, 0.389397, 0.974401) and period
    /// 6.935668 s (docs/REFERENCES.md s. 7).
    #[test]
    fn torque_free_top_conserves_invariants_and_matches_the_analytic_motion() {
        let mut b = top();
        let zero = [0.0; 3];
        let (e0, l0) = (b.kinetic_energy(), b.angular_momentum());
        let dt = 1e-3;
        let mut crossings = Vec::new();
        let mut prev_w1 = b.state.angular_velocity[1];
        for step in 1..=20000 {
            b.advance(dt, &zero).unwrap();
            let w = b.state.angular_velocity;
            // omega_2 rises through zero once per period
            if prev_w1 < 0.0 && w[1] >= 0.0 {
                crossings.push(step as f64 * dt - dt * w[1] / (w[1] - prev_w1));
            }
            prev_w1 = w[1];
            if step == 10000 {
                assert_relative_eq!(w[0], -0.921070, epsilon = 2e-5);
                assert_relative_eq!(w[1], 0.389397, epsilon = 2e-5);
                assert_relative_eq!(w[2], 0.974401, epsilon = 2e-5);
            }
        }
        assert_relative_eq!(b.kinetic_energy(), e0, max_relative = 1e-10);
        let l = b.angular_momentum();
        for k in 0..3 {
            assert_relative_eq!(l[k], l0[k], epsilon = 1e-10);
        }
        let period = crossings[1] - crossings[0];
        assert_relative_eq!(period, 6.935668, max_relative = 1e-5);
        // the attitude stays orthogonal
        let r = &b.state.rotation;
        let rtr = mat_mul(
            &[
                [r[0][0], r[1][0], r[2][0]],
                [r[0][1], r[1][1], r[2][1]],
                [r[0][2], r[1][2], r[2][2]],
            ],
            r,
        );
        for i in 0..3 {
            for j in 0..3 {
                assert_relative_eq!(rtr[i][j], if i == j { 1.0 } else { 0.0 }, epsilon = 1e-12);
            }
        }
    }

    fn sphere_mesh(n_lat: usize, n_lon: usize) -> RigidSurface {
        let mut nodes = vec![[0.0, 0.0, 1.0]];
        for i in 1..n_lat {
            let th = PI * i as f64 / n_lat as f64;
            for j in 0..n_lon {
                let ph = 2.0 * PI * j as f64 / n_lon as f64;
                nodes.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
            }
        }
        nodes.push([0.0, 0.0, -1.0]);
        let south = nodes.len() - 1;
        let ring = |i: usize, j: usize| 1 + (i - 1) * n_lon + j % n_lon;
        let mut triangles = Vec::new();
        for j in 0..n_lon {
            triangles.push([0, ring(1, j), ring(1, j + 1)]);
            triangles.push([south, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)]);
            for i in 1..n_lat - 1 {
                triangles.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                triangles.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
            }
        }
        RigidSurface::Mesh {
            nodes,
            triangles,
            quads: vec![],
        }
    }

    /// A closed faceted surface: a uniform pressure gives no net force, a hydrostatic one the
    /// buoyancy rho g V of the faceted volume, both to round-off (docs/REFERENCES.md s. 7).
    #[test]
    fn uniform_and_hydrostatic_pressure_on_closed_surfaces() {
        let (rho, g) = (1000.0, 9.81);
        let mesh = sphere_mesh(12, 24);
        let RigidSurface::Mesh { nodes, .. } = &mesh else {
            unreachable!()
        };
        let uniform = vec![2.0e5; nodes.len()];
        let hydro: Vec<f64> = nodes.iter().map(|x| 1.0e5 - rho * g * x[2]).collect();
        let (f, m) = mesh.load(&uniform, [0.0; 3]);
        assert!(f.iter().chain(&m).all(|v| v.abs() < 1e-8), "{f:?} {m:?}");
        let (f, _) = mesh.load(&hydro, [0.0; 3]);
        let buoyancy = rho * g * mesh.volume();
        assert_relative_eq!(f[2], buoyancy, max_relative = 1e-12);
        assert!(f[0].abs() < 1e-8 && f[1].abs() < 1e-8);
        // the same for a meridian revolved about the axis
        let n = 32;
        let meridian: Vec<[f64; 2]> = (0..=n)
            .map(|i| {
                let th = PI * i as f64 / n as f64;
                [if i == 0 || i == n { 0.0 } else { th.sin() }, th.cos()]
            })
            .collect();
        let axi = RigidSurface::Axisymmetric {
            nodes: meridian.clone(),
        };
        let (f, _) = axi.load(&vec![3.0e5; n + 1], [0.0; 3]);
        assert!(f[2].abs() < 1e-8);
        let hydro: Vec<f64> = meridian.iter().map(|x| 1.0e5 - rho * g * x[1]).collect();
        let (f, _) = axi.load(&hydro, [0.0; 3]);
        assert_relative_eq!(f[2], rho * g * axi.volume(), max_relative = 1e-12);
    }

    #[test]
    fn bad_specs_are_errors() {
        let mut spec = top().spec;
        spec.mass_kg = 0.0;
        assert!(RigidBody::new(spec.clone()).is_err());
        spec.mass_kg = 1.0;
        spec.surface = RigidSurface::Axisymmetric {
            nodes: vec![[0.0, 1.0], [1.0, 0.0], [0.0, -1.0]],
        };
        let e = RigidBody::new(spec).unwrap_err().to_string();
        assert!(e.contains("axis"), "{e}");
    }
}
