//! A shell model stepped in time: the free-free stiffness, mass and per-material Rayleigh
//! damping (`C = sum_e alpha_s M_e + beta_s K_e`, each element with its section's
//! coefficients) on one sparse pattern, the Newmark / HHT / generalised-alpha family of
//! [`crate::dynamics::step`] with the step chosen at every step, the effective matrix
//! `c_m M + c_c C + c_k K` factorised by the faer sparse Cholesky on the symbolic analysis done
//! once (numerically again only when dt changes, then one step of iterative refinement), the
//! consistent initial acceleration `M a0 = f0 - C v0 - K u0`, the energy bookkeeping of
//! [`crate::dynamics::EnergyBalance`], and a checkpoint to repeat a coupling window.
//!
//! The wetted face ([`WettedFace`]) is a set of cells and the side the liquid touches: a
//! pressure `p` (interpolated from its nodal values with the shape functions) pushes the
//! shell away from the liquid, force `-p n dA` with `n` the normal into the liquid
//! (consistent nodal loads, [`super::element_pressure_load_matrix`]). The liquid's added-mass
//! operator of a coupled step ([`ShellTransient::advance_with_added_mass`]) is taken
//! implicitly, as for the axisymmetric model (`super::added_mass`).

use super::added_mass::{columns, AddedTerm, Woodbury};
use super::element::{element_pressure_load_matrix, ElementGeometry};
use super::mesh::ShellCell;
use super::model::{Assembled, ShellModel, Supports, DOFS_PER_NODE};
use super::{ShellError, ShellResult};
use crate::dynamics::{
    step, EnergyBalance, EquationKinematics, SchemeParameters, SecondOrderSystem, TimeScheme,
};
use crate::sparse::{dot, Factorisation};
use std::collections::BTreeMap;

/// The side of the shell the liquid touches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WettedSide {
    /// The side the cell normals `g_r x g_s` point to (the directors of the generated meshes:
    /// +z for the plates, outward for spheres and cylinders).
    Positive,
    /// The opposite side.
    Negative,
}

/// The cells the liquid touches and on which side.
#[derive(Clone, Debug, PartialEq)]
pub struct WettedFace {
    /// Cell indices of the mesh.
    pub cells: Vec<usize>,
    /// The side of those cells the liquid is on.
    pub side: WettedSide,
}

/// The wetted surface as the fluid sees it.
#[derive(Clone, Debug)]
pub struct ShellWetted {
    /// The mesh node of each wetted node (ascending).
    pub nodes: Vec<usize>,
    /// Reference coordinates of each wetted node, m.
    pub coordinates_m: Vec<[f64; 3]>,
    /// Wetted triangles (wetted-node indices), counter-clockwise seen from the liquid.
    pub triangles: Vec<[usize; 3]>,
    /// Wetted quadrilaterals, likewise.
    pub quads: Vec<[usize; 4]>,
    /// For each wetted node, the equations its unit pressure loads (N per Pa).
    load: Vec<Vec<(usize, f64)>>,
    /// For each wetted node, the equations of its three translations (if free).
    translation: Vec<[Option<usize>; 3]>,
}

/// How the transient run starts.
#[derive(Clone, Debug, PartialEq)]
pub enum ShellInitialState {
    /// u = 0, v = 0, a consistent with the initial load.
    Rest,
    /// Static equilibrium under the initial load: u = K^-1 f0, v = 0.
    StaticEquilibrium,
    /// Given nodal displacements and velocities (6 per node: translations, rotations).
    Given {
        /// Displacements (m) and rotations (rad) of every node.
        displacement: Vec<[f64; 6]>,
        /// Velocities (m/s, rad/s) of every node.
        velocity: Vec<[f64; 6]>,
    },
}

/// Motion of the wetted nodes at the end of a step (3 translation components per node).
#[derive(Clone, Debug, PartialEq)]
pub struct ShellStepState {
    /// Time, s.
    pub time_s: f64,
    /// Displacements, m.
    pub displacement_m: Vec<[f64; 3]>,
    /// Velocities, m/s.
    pub velocity_m_s: Vec<[f64; 3]>,
    /// Accelerations, m/s^2.
    pub acceleration_m_s2: Vec<[f64; 3]>,
}

/// The assembled free-free system with its cached effective factorisation and, in a coupled
/// step, the liquid's added mass.
struct ShellSystem {
    asm: Assembled,
    damped: bool,
    cache: Option<(f64, [f64; 3], Factorisation)>,
    refactorisations: usize,
    /// The last operator received.
    added: Option<AddedTerm>,
    /// Whether the current step takes it.
    added_active: bool,
    /// `B^-1 E` for the cached factor and the current operator's equations.
    wet_columns: Option<Vec<Vec<f64>>>,
    /// The capacitance LU for (dt, c_a, operator version).
    correction: Option<(f64, f64, u64, Woodbury)>,
}

impl ShellSystem {
    fn ensure_factor(&mut self, dt: f64, c: [f64; 3]) -> crate::Result<()> {
        let fresh = matches!(&self.cache, Some((d, cc, _)) if *d == dt && *cc == c);
        if !fresh {
            let a = &self.asm;
            let vals: Vec<f64> = (0..a.k.len())
                .map(|p| c[0] * a.m[p] + c[1] * a.c[p] + c[2] * a.k[p])
                .collect();
            let f = a.pattern.factorise(&vals, "shell effective matrix")?;
            self.cache = Some((dt, c, f));
            self.refactorisations += 1;
            self.wet_columns = None;
            self.correction = None;
        }
        Ok(())
    }

    fn prepare_added(&mut self, dt: f64, c_a: f64) {
        let (Some(term), Some((_, _, f))) = (&self.added, &self.cache) else {
            return;
        };
        if self.wet_columns.is_none() {
            let n = self.asm.pattern.n();
            self.wet_columns = Some(columns(n, &term.eqs, |x| f.solve_in_place(x)));
        }
        let fresh = matches!(&self.correction, Some((d, c, v, _)) if *d == dt && *c == c_a && *v == term.version);
        if !fresh {
            let y = self.wet_columns.as_deref().expect("computed above");
            self.correction = Some((dt, c_a, term.version, Woodbury::new(term, c_a, y)));
        }
    }

    fn apply_inverse(&self, x: &mut [f64], with_added: bool) -> crate::Result<()> {
        self.cache
            .as_ref()
            .expect("factorised before use")
            .2
            .solve_in_place(x);
        if with_added {
            if let (Some(term), Some(y), Some((_, _, _, w))) =
                (&self.added, &self.wet_columns, &self.correction)
            {
                w.apply(term, y, x)?;
            }
        }
        Ok(())
    }

    /// `(c_m M + c_c C + c_k K + c_a M_a) x = rhs`, then one step of iterative refinement
    /// (the energy identity of average acceleration holds to round-off only if the step
    /// equations are solved to round-off).
    fn solve_full(&mut self, dt: f64, c: [f64; 3], c_a: f64, rhs: &mut [f64]) -> crate::Result<()> {
        self.ensure_factor(dt, c)?;
        let with_added = self.added_active && c_a != 0.0 && self.added.is_some();
        if with_added {
            self.prepare_added(dt, c_a);
        }
        let b = rhs.to_vec();
        self.apply_inverse(rhs, with_added)?;
        let n = b.len();
        let mut r = b;
        let mut t = vec![0.0; n];
        for (vals, coef) in [
            (&self.asm.m, c[0]),
            (&self.asm.c, c[1]),
            (&self.asm.k, c[2]),
        ] {
            if coef != 0.0 {
                self.asm.pattern.mul(vals, rhs, &mut t);
                r.iter_mut().zip(&t).for_each(|(ri, ti)| *ri -= coef * ti);
            }
        }
        if with_added {
            if let Some(term) = &self.added {
                term.mul_add(-c_a, rhs, &mut r);
            }
        }
        self.apply_inverse(&mut r, with_added)?;
        rhs.iter_mut().zip(&r).for_each(|(x, d)| *x += d);
        Ok(())
    }
}

impl SecondOrderSystem for ShellSystem {
    fn size(&self) -> usize {
        self.asm.pattern.n()
    }
    fn mul_mass(&self, x: &[f64], y: &mut [f64]) {
        self.asm.pattern.mul(&self.asm.m, x, y)
    }
    fn mul_damping(&self, x: &[f64], y: &mut [f64]) {
        if self.damped {
            self.asm.pattern.mul(&self.asm.c, x, y)
        } else {
            y.fill(0.0)
        }
    }
    fn mul_stiffness(&self, x: &[f64], y: &mut [f64]) {
        self.asm.pattern.mul(&self.asm.k, x, y)
    }
    fn solve_effective(&mut self, dt: f64, c: [f64; 3], rhs: &mut [f64]) -> crate::Result<()> {
        self.solve_full(dt, c, 0.0, rhs)
    }
    fn solve_effective_with_added_mass(
        &mut self,
        dt: f64,
        c: [f64; 4],
        rhs: &mut [f64],
    ) -> crate::Result<()> {
        self.solve_full(dt, [c[0], c[1], c[2]], c[3], rhs)
    }
}

#[derive(Clone, Debug)]
struct State {
    time_s: f64,
    kin: EquationKinematics,
    force: Vec<f64>,
    energy: EnergyBalance,
    steps: usize,
}

/// A shell model stepped in time (module documentation).
pub struct ShellTransient {
    sys: ShellSystem,
    params: SchemeParameters,
    initial: ShellInitialState,
    wetted: ShellWetted,
    node_count: usize,
    state: State,
    saved: Option<State>,
}

impl ShellTransient {
    /// Assembles the free-free matrices of `model` with `supports` (fixed at zero), the
    /// consistent pressure loads of the wetted face, and the state at t = 0 under the initial
    /// wetted pressures (one per wetted node, Pa).
    pub fn new(
        model: &ShellModel,
        supports: &Supports,
        wetted: &WettedFace,
        scheme: TimeScheme,
        initial: ShellInitialState,
        initial_pressures_pa: &[f64],
    ) -> ShellResult<Self> {
        let params = scheme.parameters()?;
        let asm = model.assemble_free(supports)?;
        let damped = model.sections.iter().any(|s| s.is_damped());
        let wetted = wetted_surface(model, &asm, wetted)?;
        let mut sys = ShellSystem {
            asm,
            damped,
            cache: None,
            refactorisations: 0,
            added: None,
            added_active: false,
            wet_columns: None,
            correction: None,
        };
        let node_count = model.mesh.nodes.len();
        let f0 = load(&sys, &wetted, initial_pressures_pa)?;
        let state = initial_state(&mut sys, &initial, node_count, 0.0, f0)?;
        Ok(ShellTransient {
            sys,
            params,
            initial,
            wetted,
            node_count,
            state,
            saved: None,
        })
    }

    /// Replaces the initial load before the first step (the coupling's initial pressures):
    /// the run restarts at `time_s` from the initial description under the new load, the
    /// initial acceleration consistent with it. Fails after the first step.
    pub fn set_initial_loads(
        &mut self,
        time_s: f64,
        initial_pressures_pa: &[f64],
    ) -> ShellResult<()> {
        if self.state.steps > 0 {
            return Err(ShellError::Transient(format!(
                "the initial loads come before the first step ({} steps taken)",
                self.state.steps
            )));
        }
        let f0 = load(&self.sys, &self.wetted, initial_pressures_pa)?;
        self.state = initial_state(&mut self.sys, &self.initial, self.node_count, time_s, f0)?;
        self.saved = None;
        Ok(())
    }

    /// The wetted surface.
    pub fn wetted(&self) -> &ShellWetted {
        &self.wetted
    }
    /// Number of equations (free DOFs).
    pub fn equations(&self) -> usize {
        self.sys.size()
    }
    /// The equation of DOF `dof` (0..6) of node `node`, if free.
    pub fn equation(&self, node: usize, dof: usize) -> Option<usize> {
        self.sys
            .asm
            .free
            .get(DOFS_PER_NODE * node + dof)
            .copied()
            .flatten()
    }
    /// Time of the current state, s.
    pub fn time_s(&self) -> f64 {
        self.state.time_s
    }
    /// Steps since the start.
    pub fn steps(&self) -> usize {
        self.state.steps
    }
    /// The energy bookkeeping now.
    pub fn energy(&self) -> EnergyBalance {
        self.state.energy
    }
    /// Numeric factorisations of the effective matrix so far.
    pub fn refactorisations(&self) -> usize {
        self.sys.refactorisations
    }
    /// Displacements, velocities and accelerations now (equation space).
    pub fn kinematics(&self) -> &EquationKinematics {
        &self.state.kin
    }
    /// The nodal values (6 per node) of an equation-space vector (0 on fixed DOFs).
    pub fn expand(&self, x: &[f64]) -> Vec<[f64; 6]> {
        let mut out = vec![[0.0; 6]; self.node_count];
        for (g, e) in self.sys.asm.free.iter().enumerate() {
            if let Some(i) = e {
                out[g / DOFS_PER_NODE][g % DOFS_PER_NODE] = x[*i];
            }
        }
        out
    }
    /// The equation-space vector of nodal values (6 per node; fixed DOFs dropped).
    pub fn restrict(&self, nodal: &[[f64; 6]]) -> Vec<f64> {
        let mut x = vec![0.0; self.equations()];
        for (g, e) in self.sys.asm.free.iter().enumerate() {
            if let (Some(i), Some(v)) = (e, nodal.get(g / DOFS_PER_NODE)) {
                x[*i] = v[g % DOFS_PER_NODE];
            }
        }
        x
    }
    /// Nodal displacements and rotations now.
    pub fn nodal_displacements(&self) -> Vec<[f64; 6]> {
        self.expand(&self.state.kin.u)
    }
    /// y = M x (equation space).
    pub fn mul_mass(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        self.sys.mul_mass(x, &mut y);
        y
    }
    /// The equation-space load of wetted nodal pressures (Pa, one per wetted node).
    pub fn load(&self, nodal_pressures_pa: &[f64]) -> ShellResult<Vec<f64>> {
        load(&self.sys, &self.wetted, nodal_pressures_pa)
    }

    /// Advances by `dt` under the wetted pressures at the end of the step; returns the motion
    /// of the wetted nodes.
    pub fn advance(&mut self, dt: f64, nodal_pressures_pa: &[f64]) -> ShellResult<ShellStepState> {
        let f1 = self.load(nodal_pressures_pa)?;
        self.advance_with_load(dt, f1)?;
        Ok(self.wetted_state())
    }

    /// Takes the operator `s` (`n x 3n`, row-major) as the current added mass (rebuilt only
    /// when it differs from the last one).
    fn set_added_mass(&mut self, s: &[f64]) -> ShellResult<()> {
        if self.sys.added.as_ref().is_some_and(|t| t.is(s)) {
            return Ok(());
        }
        let version = self.sys.added.as_ref().map_or(0, |t| t.version + 1);
        let term = AddedTerm::new(&self.wetted.load, &self.wetted.translation, s, version)?;
        if self.sys.added.as_ref().is_none_or(|t| t.eqs != term.eqs) {
            self.sys.wet_columns = None;
        }
        self.sys.added = Some(term);
        self.sys.correction = None;
        Ok(())
    }

    /// Advances by `dt` with the wetted pressures `loads - S a1` at the end of the step, `S`
    /// the liquid's added-mass operator (`n` by `3 n`, row-major, Pa per m/s^2) and `a1` the
    /// wetted nodes' end-of-step accelerations, taken implicitly (`super::added_mass`); the
    /// end-of-step force `f1 - M_a a1` is the next step's start force. Without an operator,
    /// [`ShellTransient::advance`].
    pub fn advance_with_added_mass(
        &mut self,
        dt: f64,
        nodal_pressures_pa: &[f64],
        added_mass: Option<&[f64]>,
    ) -> ShellResult<ShellStepState> {
        let Some(s) = added_mass else {
            return self.advance(dt, nodal_pressures_pa);
        };
        let f1 = self.load(nodal_pressures_pa)?;
        self.set_added_mass(s)?;
        self.sys.added_active = true;
        let r = self.advance_with_load(dt, f1);
        self.sys.added_active = false;
        r?;
        Ok(self.wetted_state())
    }

    /// [`ShellTransient::set_initial_loads`] with the liquid's added-mass operator: the
    /// initial acceleration solves `(M + M_a) a0 = f0 - C v0 - K u0` and the initial force is
    /// `f0 - M_a a0`.
    pub fn set_initial_loads_with_added_mass(
        &mut self,
        time_s: f64,
        initial_pressures_pa: &[f64],
        added_mass: Option<&[f64]>,
    ) -> ShellResult<()> {
        let Some(s) = added_mass else {
            return self.set_initial_loads(time_s, initial_pressures_pa);
        };
        self.set_added_mass(s)?;
        self.sys.added_active = true;
        let r = self.set_initial_loads(time_s, initial_pressures_pa);
        self.sys.added_active = false;
        r
    }

    /// Advances by `dt` with the load `f1` (equation space) at the end of the step.
    pub fn advance_with_load(&mut self, dt: f64, f1: Vec<f64>) -> ShellResult<()> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(crate::StructError::InvalidTimeStep(dt).into());
        }
        if f1.len() != self.equations() {
            return Err(ShellError::Transient(format!(
                "a load of {} values for {} equations",
                f1.len(),
                self.equations()
            )));
        }
        let s0 = &self.state;
        let k1 = step(&mut self.sys, &self.params, dt, &s0.kin, &s0.force, &f1)?;
        let mut f1 = f1;
        if let (true, Some(term)) = (self.sys.added_active, &self.sys.added) {
            term.mul_add(-1.0, &k1.a, &mut f1);
        }
        let n = k1.u.len();
        let du: Vec<f64> = (0..n).map(|i| k1.u[i] - s0.kin.u[i]).collect();
        let fbar: Vec<f64> = (0..n).map(|i| 0.5 * (s0.force[i] + f1[i])).collect();
        let vbar: Vec<f64> = (0..n).map(|i| 0.5 * (s0.kin.v[i] + k1.v[i])).collect();
        let mut cv = vec![0.0; n];
        self.sys.mul_damping(&vbar, &mut cv);
        let mut energy = s0.energy;
        energy.external_work_j += dot(&du, &fbar);
        energy.damping_dissipation_j += dot(&du, &cv);
        let (ke, se) = energies(&self.sys, &k1);
        energy.kinetic_j = ke;
        energy.strain_j = se;
        self.state = State {
            time_s: s0.time_s + dt,
            kin: k1,
            force: f1,
            energy,
            steps: s0.steps + 1,
        };
        Ok(())
    }

    /// Motion of the wetted nodes now.
    pub fn wetted_state(&self) -> ShellStepState {
        let pick = |x: &[f64]| -> Vec<[f64; 3]> {
            self.wetted
                .nodes
                .iter()
                .map(|&node| {
                    let mut v = [0.0; 3];
                    for (d, c) in v.iter_mut().enumerate() {
                        if let Some(i) = self.equation(node, d) {
                            *c = x[i];
                        }
                    }
                    v
                })
                .collect()
        };
        ShellStepState {
            time_s: self.state.time_s,
            displacement_m: pick(&self.state.kin.u),
            velocity_m_s: pick(&self.state.kin.v),
            acceleration_m_s2: pick(&self.state.kin.a),
        }
    }

    /// Saves the current state.
    pub fn checkpoint(&mut self) {
        self.saved = Some(self.state.clone());
    }

    /// Returns to the last checkpoint (kept, so it can be restored again).
    pub fn restore(&mut self) -> ShellResult<()> {
        self.state = self.saved.clone().ok_or(crate::StructError::NoCheckpoint)?;
        Ok(())
    }
}

/// The wetted nodes, oriented cells and unit-pressure loads of a wetted face.
fn wetted_surface(
    model: &ShellModel,
    asm: &Assembled,
    face: &WettedFace,
) -> ShellResult<ShellWetted> {
    let mesh = &model.mesh;
    let sign = match face.side {
        WettedSide::Positive => 1.0,
        WettedSide::Negative => -1.0,
    };
    let mut index: BTreeMap<usize, usize> = BTreeMap::new();
    for &e in &face.cells {
        let cell = mesh.cells.get(e).ok_or_else(|| ShellError::BadElement {
            element: e,
            detail: format!(
                "a wetted cell that does not exist ({} cells)",
                mesh.cells.len()
            ),
        })?;
        for &k in cell.nodes() {
            index.insert(k, 0);
        }
    }
    let nodes: Vec<usize> = index.keys().copied().collect();
    for (j, k) in nodes.iter().enumerate() {
        index.insert(*k, j);
    }
    let mut triangles = Vec::new();
    let mut quads = Vec::new();
    let mut acc: Vec<BTreeMap<usize, f64>> = vec![BTreeMap::new(); nodes.len()];
    for &e in &face.cells {
        let cell = &mesh.cells[e];
        let ids = cell.nodes();
        let coords: Vec<[f64; 3]> = ids.iter().map(|&k| mesh.nodes[k]).collect();
        let dirs: Vec<[f64; 3]> = ids.iter().map(|&k| mesh.directors[k]).collect();
        let pm = element_pressure_load_matrix(&ElementGeometry {
            element: e,
            coords: &coords,
            directors: &dirs,
        })?;
        for (i, &ni) in ids.iter().enumerate() {
            for (j, &nj) in ids.iter().enumerate() {
                for d in 0..3 {
                    if let Some(q) = asm.free[DOFS_PER_NODE * ni + d] {
                        *acc[index[&nj]].entry(q).or_insert(0.0) += sign * pm[i][j][d];
                    }
                }
            }
        }
        let w: Vec<usize> = ids.iter().map(|k| index[k]).collect();
        // counter-clockwise seen from the liquid: the cell's order on the positive side
        match (cell, face.side) {
            (ShellCell::Tri(_), WettedSide::Positive) => triangles.push([w[0], w[1], w[2]]),
            (ShellCell::Tri(_), WettedSide::Negative) => triangles.push([w[0], w[2], w[1]]),
            (ShellCell::Quad(_), WettedSide::Positive) => quads.push([w[0], w[1], w[2], w[3]]),
            (ShellCell::Quad(_), WettedSide::Negative) => quads.push([w[0], w[3], w[2], w[1]]),
        }
    }
    let translation = nodes
        .iter()
        .map(|&k| {
            let mut t = [None; 3];
            for (d, e) in t.iter_mut().enumerate() {
                *e = asm.free[DOFS_PER_NODE * k + d];
            }
            t
        })
        .collect();
    Ok(ShellWetted {
        coordinates_m: nodes.iter().map(|&k| mesh.nodes[k]).collect(),
        nodes,
        triangles,
        quads,
        translation,
        load: acc.into_iter().map(|m| m.into_iter().collect()).collect(),
    })
}

fn load(sys: &ShellSystem, wetted: &ShellWetted, p: &[f64]) -> ShellResult<Vec<f64>> {
    let mut f = vec![0.0; sys.size()];
    if p.is_empty() {
        return Ok(f);
    }
    if p.len() != wetted.nodes.len() {
        return Err(ShellError::Transient(format!(
            "{} pressures for {} wetted nodes",
            p.len(),
            wetted.nodes.len()
        )));
    }
    for (j, (pj, col)) in p.iter().zip(&wetted.load).enumerate() {
        if !pj.is_finite() {
            return Err(ShellError::NonFinite {
                what: format!(
                    "the pressure at wetted node {j} (mesh node {})",
                    wetted.nodes[j]
                ),
            });
        }
        for &(q, w) in col {
            f[q] += w * pj;
        }
    }
    Ok(f)
}

fn initial_state(
    sys: &mut ShellSystem,
    initial: &ShellInitialState,
    node_count: usize,
    time_s: f64,
    f0: Vec<f64>,
) -> ShellResult<State> {
    let n = sys.size();
    let restrict = |nodal: &[[f64; 6]], what: &str| -> ShellResult<Vec<f64>> {
        if nodal.len() != node_count {
            return Err(ShellError::Transient(format!(
                "an initial {what} of {} nodes for a mesh of {node_count}",
                nodal.len()
            )));
        }
        let mut x = vec![0.0; n];
        for (g, e) in sys.asm.free.iter().enumerate() {
            if let Some(i) = e {
                x[*i] = nodal[g / DOFS_PER_NODE][g % DOFS_PER_NODE];
            }
        }
        Ok(x)
    };
    let (u, v) = match initial {
        ShellInitialState::Rest => (vec![0.0; n], vec![0.0; n]),
        ShellInitialState::StaticEquilibrium => {
            let k = sys.asm.pattern.factorise(&sys.asm.k, "shell stiffness")?;
            let mut u = f0.clone();
            k.solve_in_place(&mut u);
            (u, vec![0.0; n])
        }
        ShellInitialState::Given {
            displacement,
            velocity,
        } => (
            restrict(displacement, "displacement")?,
            restrict(velocity, "velocity")?,
        ),
    };
    // consistent initial acceleration: M a0 = f0 - C v0 - K u0
    let mut a = f0.clone();
    let mut t = vec![0.0; n];
    sys.mul_stiffness(&u, &mut t);
    a.iter_mut().zip(&t).for_each(|(x, y)| *x -= y);
    sys.mul_damping(&v, &mut t);
    a.iter_mut().zip(&t).for_each(|(x, y)| *x -= y);
    let mf = sys.asm.pattern.factorise(&sys.asm.m, "shell mass")?;
    let mut f0 = f0;
    let added = sys.added.as_ref().filter(|_| sys.added_active);
    match added {
        None => mf.solve_in_place(&mut a),
        Some(term) => {
            // (M + M_a) a0 = r by Woodbury on the mass factor, one step of refinement
            let y = columns(n, &term.eqs, |x| mf.solve_in_place(x));
            let w = Woodbury::new(term, 1.0, &y);
            let solve = |x: &mut [f64]| -> ShellResult<()> {
                mf.solve_in_place(x);
                w.apply(term, &y, x)?;
                Ok(())
            };
            let r = a.clone();
            solve(&mut a)?;
            let mut res = r;
            sys.mul_mass(&a, &mut t);
            res.iter_mut().zip(&t).for_each(|(x, y)| *x -= y);
            term.mul_add(-1.0, &a, &mut res);
            solve(&mut res)?;
            a.iter_mut().zip(&res).for_each(|(x, d)| *x += d);
            term.mul_add(-1.0, &a, &mut f0);
        }
    }
    let kin = EquationKinematics { u, v, a };
    let (ke, se) = energies(sys, &kin);
    let energy = EnergyBalance {
        kinetic_j: ke,
        strain_j: se,
        initial_j: ke + se,
        ..EnergyBalance::default()
    };
    Ok(State {
        time_s,
        kin,
        force: f0,
        energy,
        steps: 0,
    })
}

fn energies(sys: &ShellSystem, k: &EquationKinematics) -> (f64, f64) {
    let a = &sys.asm;
    (
        0.5 * a.pattern.quadratic_form(&a.m, &k.v),
        0.5 * a.pattern.quadratic_form(&a.k, &k.u),
    )
}
