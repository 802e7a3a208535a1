//! A shell model behind the coupling protocol: [`ShellServer`] wraps a [`ShellTransient`].
//!
//! The handshake is three-dimensional ([`GeometryKind::ThreeDimensional`]): the wetted nodes'
//! reference coordinates, the wetted triangles and quadrilaterals (counter-clockwise seen
//! from the liquid), the symmetry planes the fluid mirrors across, and the structure node id
//! of each wetted node (mesh index + 1, or the Gmsh node tag). Loads are nodal pressures (tractions are refused);
//! replies carry three components per wetted node: the displacement, velocity and
//! acceleration of the mid-surface at the end of the step.
//!
//! Capabilities: `accelerations`, `checkpoint` and `added-mass`: with
//! [`protocol::StepFlags::ADDED_MASS`] the step (and the initial loads) take the liquid's
//! operator (`n x 3n` in 3D) implicitly ([`ShellTransient::advance_with_added_mass`]): the
//! reply is the step under the pressures `loads - S a`, `a` the accelerations it replies.

use protocol::{
    GeometryKind, Kinematics, SolverError, StepInput, StructureSolver, SymmetryPlane,
    WettedSurface, CAP_ADDED_MASS, CAP_CHECKPOINT,
};

use super::transient::{ShellStepState, ShellTransient};
use crate::server::{check_time, pressures};

/// A [`ShellTransient`] as a protocol structure.
pub struct ShellServer {
    solver: ShellTransient,
    surface: WettedSurface,
}

impl ShellServer {
    /// Wraps a solver (its current state is the initial state) with the symmetry planes the
    /// fluid must mirror the wetted surface across.
    pub fn new(solver: ShellTransient, symmetry_planes: Vec<SymmetryPlane>) -> Self {
        let w = solver.wetted();
        let surface = WettedSurface {
            geometry: GeometryKind::ThreeDimensional,
            symmetry_planes,
            node_coordinates_m: w.coordinates_m.iter().flatten().copied().collect(),
            segments: vec![],
            triangles: w.triangles.iter().flatten().map(|&i| i as u32).collect(),
            quads: w.quads.iter().flatten().map(|&i| i as u32).collect(),
            structure_node: w.nodes.iter().map(|&n| n as u64 + 1).collect(),
        };
        ShellServer { solver, surface }
    }

    /// The server with the structure node id of every mesh node (`ids[k]` for node `k`, for
    /// instance Gmsh node tags) in the handshake instead of index + 1.
    pub fn with_node_ids(mut self, ids: &[u64]) -> Self {
        for (s, &k) in self
            .surface
            .structure_node
            .iter_mut()
            .zip(&self.solver.wetted().nodes)
        {
            if let Some(&id) = ids.get(k) {
                *s = id;
            }
        }
        self
    }

    /// The solver.
    pub fn solver(&self) -> &ShellTransient {
        &self.solver
    }

    /// Gives the solver back.
    pub fn into_solver(self) -> ShellTransient {
        self.solver
    }
}

fn write_state(s: &ShellStepState, out: &mut Kinematics<'_>) {
    for (j, (d, v)) in s.displacement_m.iter().zip(&s.velocity_m_s).enumerate() {
        out.displacements[3 * j..3 * j + 3].copy_from_slice(d);
        out.velocities[3 * j..3 * j + 3].copy_from_slice(v);
    }
    if let Some(a) = out.accelerations.as_deref_mut() {
        for (j, x) in s.acceleration_m_s2.iter().enumerate() {
            a[3 * j..3 * j + 3].copy_from_slice(x);
        }
    }
}

impl StructureSolver for ShellServer {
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
