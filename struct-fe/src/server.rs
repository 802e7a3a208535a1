//! Protocol adapters: the structure solvers of this crate behind `protocol::StructureSolver`,
//! ready for `protocol::serve` (iceoryx2) or `protocol::LocalTransport` (in process).
//!
//! - [`RigidServer`] wraps a [`RigidBody`]: the wetted surface is its [`RigidSurface`]
//!   (axisymmetric meridian as segments between consecutive nodes, or 3D triangles and
//!   quadrilaterals); loads are nodal pressures; replies carry the nodal displacements,
//!   velocities and accelerations ([`RigidBody::node_acceleration`]).
//! - [`FeServer`] wraps a [`TransientSolver`]: the wetted surface is the model's wetted edge
//!   chain; replies carry the Newmark end-of-step kinematics of the wetted nodes.
//!
//! Both announce `accelerations`, `checkpoint` and `added-mass` ([`RigidServer`] takes the
//! liquid's added-mass operator into its translational solve, [`FeServer`] into its implicit
//! step as the added mass `L S P` on the wetted equations), accept pressures
//! only (no `tractions`), apply the initial loads ([`protocol::StepFlags::INITIAL_LOADS`]) and refuse a step whose
//! start time is not the structure's current time (a missing restore, or a skipped step).
//! Everything is SI; see `docs/STRUCTURE.md`.

use protocol::{
    GeometryKind, Kinematics, LoadKind, SolverError, StepInput, StructureSolver, WettedSurface,
    CAP_ADDED_MASS, CAP_CHECKPOINT,
};

use crate::dynamics::{StepState, TransientSolver};
use crate::rigid::{RigidBody, RigidSurface};
use crate::CoupledStructure as _;

/// The pressures of a request (pressures only: tractions are refused).
pub(crate) fn pressures<'a>(input: &StepInput<'a>) -> Result<&'a [f64], SolverError> {
    if input.load_kind != LoadKind::Pressure {
        return Err(format!(
            "this structure takes nodal pressures only, not {:?} loads",
            input.load_kind
        )
        .into());
    }
    Ok(input.loads)
}

/// Refuses a step that does not start where the structure is (to round-off of the step).
pub(crate) fn check_time(input: &StepInput<'_>, now_s: f64) -> Result<(), SolverError> {
    let tol = 1e-6 * input.dt + 1e-12 * now_s.abs().max(input.time.abs());
    if (input.time - now_s).abs() > tol {
        return Err(format!(
            "step {} iteration {} starts at t = {:.17e} s but the structure is at t = {:.17e} s \
             (a repeated iteration needs restore-checkpoint)",
            input.step, input.iteration, input.time, now_s
        )
        .into());
    }
    Ok(())
}

/// A [`RigidBody`] as a protocol structure.
///
/// Axisymmetric bodies report two components per node, `(dr, dz)`: `dr = 0` (only the axial
/// translation can move) and `dz` the axial displacement of the body (likewise velocities
/// and accelerations). 3D bodies report `x(t) - X` per node, the node velocity and the node
/// acceleration of the rigid motion.
pub struct RigidServer {
    body: RigidBody,
}

impl RigidServer {
    /// Wraps a body (its current state is the initial state).
    pub fn new(body: RigidBody) -> Self {
        RigidServer { body }
    }

    /// The body.
    pub fn body(&self) -> &RigidBody {
        &self.body
    }

    /// Gives the body back.
    pub fn into_body(self) -> RigidBody {
        self.body
    }

    fn write(&self, out: &mut Kinematics<'_>) {
        let b = &self.body;
        match &b.spec.surface {
            RigidSurface::Axisymmetric { nodes } => {
                let s = &b.state;
                let az = b.accelerations().0[2];
                for j in 0..nodes.len() {
                    out.displacements[2 * j] = 0.0;
                    out.displacements[2 * j + 1] = s.displacement_m[2];
                    out.velocities[2 * j] = 0.0;
                    out.velocities[2 * j + 1] = s.velocity_m_s[2];
                    if let Some(a) = out.accelerations.as_deref_mut() {
                        a[2 * j] = 0.0;
                        a[2 * j + 1] = az;
                    }
                }
            }
            RigidSurface::Mesh { nodes, .. } => {
                for j in 0..nodes.len() {
                    let x = b.node_position(j);
                    let x0 = b.spec.surface.reference_position(j);
                    let v = b.node_velocity(j);
                    for k in 0..3 {
                        out.displacements[3 * j + k] = x[k] - x0[k];
                        out.velocities[3 * j + k] = v[k];
                    }
                    if let Some(a) = out.accelerations.as_deref_mut() {
                        let acc = b.node_acceleration(j);
                        a[3 * j..3 * j + 3].copy_from_slice(&acc);
                    }
                }
            }
        }
    }
}

impl StructureSolver for RigidServer {
    fn wetted_surface(&self) -> WettedSurface {
        rigid_wetted_surface(&self.body.spec.surface)
    }

    fn provides_accelerations(&self) -> bool {
        true
    }

    fn capabilities(&self) -> Vec<String> {
        vec![CAP_CHECKPOINT.to_string(), CAP_ADDED_MASS.to_string()]
    }

    fn advance(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        let p = pressures(input)?;
        check_time(input, self.body.state.time_s)?;
        self.body
            .advance_with_added_mass(input.dt, p, input.added_mass)?;
        self.write(out);
        Ok(())
    }

    fn initial_loads(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        let p = pressures(input)?;
        self.body
            .set_initial_load_with_added_mass(p, input.added_mass)?;
        self.body.state.time_s = input.time;
        self.write(out);
        Ok(())
    }

    fn checkpoint(&mut self) -> Result<(), SolverError> {
        self.body.checkpoint();
        Ok(())
    }

    fn restore(&mut self) -> Result<(), SolverError> {
        self.body.restore();
        Ok(())
    }
}

/// The protocol surface of a rigid body's wetted surface (structure node ids are the node
/// indices of the surface, from 0).
pub fn rigid_wetted_surface(surface: &RigidSurface) -> WettedSurface {
    match surface {
        RigidSurface::Axisymmetric { nodes } => WettedSurface {
            geometry: GeometryKind::Axisymmetric,
            symmetry_planes: vec![],
            node_coordinates_m: nodes.iter().flatten().copied().collect(),
            segments: (1..nodes.len() as u32).flat_map(|i| [i - 1, i]).collect(),
            triangles: vec![],
            quads: vec![],
            structure_node: (0..nodes.len() as u64).collect(),
        },
        RigidSurface::Mesh {
            nodes,
            triangles,
            quads,
        } => WettedSurface {
            geometry: GeometryKind::ThreeDimensional,
            symmetry_planes: vec![],
            node_coordinates_m: nodes.iter().flatten().copied().collect(),
            segments: vec![],
            triangles: triangles.iter().flatten().map(|&i| i as u32).collect(),
            quads: quads.iter().flatten().map(|&i| i as u32).collect(),
            structure_node: (0..nodes.len() as u64).collect(),
        },
    }
}

/// A [`TransientSolver`] (axisymmetric finite elements) as a protocol structure: two
/// components per wetted node, `(u_r, u_z)`; the accelerations are the scheme's end-of-step
/// accelerations. With [`protocol::StepFlags::ADDED_MASS`] the step (and the initial loads)
/// take the operator implicitly ([`TransientSolver::advance_with_added_mass`]): the reply is
/// the step under the pressures `loads - S a`, `a` the accelerations it replies, for every
/// time scheme. The structure node id of a wetted node is its mesh tag (Gmsh node tag, or
/// index + 1 for generated meshes).
pub struct FeServer {
    solver: TransientSolver,
    surface: WettedSurface,
}

impl FeServer {
    /// Wraps a solver (its current state is the initial state).
    pub fn new(solver: TransientSolver) -> Self {
        let w = solver.wetted_meridian();
        let tags = &solver.model().mesh.node_tags;
        let surface = WettedSurface {
            geometry: GeometryKind::Axisymmetric,
            symmetry_planes: vec![],
            node_coordinates_m: w.nodes_rz_m.iter().flatten().copied().collect(),
            segments: w.edges.iter().flatten().map(|&i| i as u32).collect(),
            triangles: vec![],
            quads: vec![],
            structure_node: w
                .structure_nodes
                .iter()
                .map(|&n| tags.get(n).copied().unwrap_or(n + 1) as u64)
                .collect(),
        };
        FeServer { solver, surface }
    }

    /// The solver.
    pub fn solver(&self) -> &TransientSolver {
        &self.solver
    }

    /// Gives the solver back.
    pub fn into_solver(self) -> TransientSolver {
        self.solver
    }
}

fn write_state(s: &StepState, out: &mut Kinematics<'_>) {
    for (j, (d, v)) in s.displacement_m.iter().zip(&s.velocity_m_s).enumerate() {
        out.displacements[2 * j..2 * j + 2].copy_from_slice(d);
        out.velocities[2 * j..2 * j + 2].copy_from_slice(v);
    }
    if let Some(a) = out.accelerations.as_deref_mut() {
        for (j, x) in s.acceleration_m_s2.iter().enumerate() {
            a[2 * j..2 * j + 2].copy_from_slice(x);
        }
    }
}

impl StructureSolver for FeServer {
    fn wetted_surface(&self) -> WettedSurface {
        self.surface.clone()
    }

    fn provides_accelerations(&self) -> bool {
        true
    }

    fn capabilities(&self) -> Vec<String> {
        vec![CAP_CHECKPOINT.to_string(), CAP_ADDED_MASS.to_string()]
    }

    fn advance(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        let p = pressures(input)?;
        check_time(input, self.solver.time_s())?;
        let s = self
            .solver
            .advance_with_added_mass(input.dt, p, input.added_mass)?;
        write_state(&s, out);
        Ok(())
    }

    fn initial_loads(
        &mut self,
        input: &StepInput<'_>,
        out: &mut Kinematics<'_>,
    ) -> Result<(), SolverError> {
        let p = pressures(input)?;
        self.solver
            .set_initial_loads_with_added_mass(input.time, p, input.added_mass)?;
        write_state(&self.solver.wetted_state(), out);
        Ok(())
    }

    fn checkpoint(&mut self) -> Result<(), SolverError> {
        self.solver.checkpoint();
        Ok(())
    }

    fn restore(&mut self) -> Result<(), SolverError> {
        self.solver.restore()?;
        Ok(())
    }
}
