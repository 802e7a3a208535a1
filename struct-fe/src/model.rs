//! The assembled structural model: equation numbering with supports, the symmetry axis and
//! rigid regions; stiffness, mass and Rayleigh damping; wetted surface and pressure loads;
//! static solutions and stress recovery.
//!
//! **Rigid motion of free parts.** The only rigid-body motion of an axisymmetric solid is a
//! translation along z. For every connected part with no z support ("free part", e.g. a
//! submerged sphere) the mass-proportional Rayleigh term is projected,
//! `C' = P' C P` with `P = I - phi phi' M / m` (phi the part's unit axial translation, m its
//! mass), so that the damping force acts on the velocity relative to the part's rigid motion:
//! `C' phi = 0` and free rigid translation is never damped. `C'` is the sparse `C` plus a
//! rank-2 update per free part, handled exactly by Woodbury's identity in the solver.

use crate::element::{self, Formulation, MassMatrix, StressRecovery};
use crate::error::{Result, StructError};
use crate::material::Material;
use crate::mesh::Mesh;
use crate::sparse::{dot, Factorisation, SymmetricPattern};
use nalgebra::Matrix4;
use std::collections::HashMap;
use std::f64::consts::PI;

/// Fixed displacement components on the nodes of a group.
#[derive(Clone, Debug, PartialEq)]
pub struct Support {
    /// Node group of the mesh.
    pub group: String,
    /// Fix the radial displacement u_r.
    pub fix_r: bool,
    /// Fix the axial displacement u_z.
    pub fix_z: bool,
}

impl Support {
    /// Both components fixed (clamp; a "fixed rigid" region is a clamp of all its nodes).
    pub fn clamp(group: &str) -> Self {
        Support {
            group: group.into(),
            fix_r: true,
            fix_z: true,
        }
    }
    /// Only u_z fixed (simple support, roller).
    pub fn axial(group: &str) -> Self {
        Support {
            group: group.into(),
            fix_r: false,
            fix_z: true,
        }
    }
}

/// A uniform pressure held constant on an edge group (for instance a sphere's interior at P_o).
#[derive(Clone, Debug, PartialEq)]
pub struct EdgePressure {
    /// Edge group of the mesh.
    pub group: String,
    /// Pressure on it, Pa.
    pub pressure_pa: f64,
}

/// Everything needed to build a model.
#[derive(Clone, Debug)]
pub struct ModelSpec {
    /// The mesh.
    pub mesh: Mesh,
    /// Materials, indexed by `Element::material`.
    pub materials: Vec<Material>,
    /// Element formulation.
    pub formulation: Formulation,
    /// Consistent or lumped mass.
    pub mass_matrix: MassMatrix,
    /// Fixed displacement components.
    pub supports: Vec<Support>,
    /// Groups that move as one rigid body (an axial translation: u_r = 0, one shared u_z).
    /// A group that is also supported in z is a fixed rigid region.
    pub rigid_regions: Vec<String>,
    /// Edge group in contact with the liquid.
    pub wetted_group: Option<String>,
    /// Constant pressure loads (part of the preload and of every step's load).
    pub constant_pressures: Vec<EdgePressure>,
    /// Uniform gravitational acceleration along z, m/s^2 (negative: downwards; 0: none). Its
    /// consistent body force `M g` (element by element, so fixed DOFs lose nothing) is part of
    /// the preload and of every step's load, like the constant pressures.
    pub gravity_z_m_s2: f64,
}

impl ModelSpec {
    /// A spec with only a mesh and materials (default formulation, no supports).
    pub fn new(mesh: Mesh, materials: Vec<Material>) -> Self {
        ModelSpec {
            mesh,
            materials,
            formulation: Formulation::default(),
            mass_matrix: MassMatrix::default(),
            supports: Vec::new(),
            rigid_regions: Vec::new(),
            wetted_group: None,
            constant_pressures: Vec::new(),
            gravity_z_m_s2: 0.0,
        }
    }
}

/// The surface handed to the fluid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WettedMeridian {
    /// Wetted node coordinates (r, z) in metres, in chain order along the meridian.
    pub nodes_rz_m: Vec<[f64; 2]>,
    /// Structure node index of each wetted node.
    pub structure_nodes: Vec<usize>,
    /// Edges as pairs of wetted-node indices, oriented so that `(-dz, dr) / L` is the outward
    /// normal of the structure (pointing into the liquid, the fluid's convention).
    pub edges: Vec<[usize; 2]>,
}

/// A connected part free to translate along the axis.
#[derive(Clone, Debug)]
pub struct FreePart {
    /// A node of the part (for messages).
    pub node: usize,
    /// Equations of the part's axial translation (phi = 1 on them).
    pub axial_equations: Vec<usize>,
    /// Mass of the part, kg.
    pub mass_kg: f64,
}

/// Symmetric low-rank update `U S U'` (the damping correction of free parts).
#[derive(Clone, Debug, Default)]
pub(crate) struct LowRank {
    pub(crate) columns: Vec<Vec<f64>>,
    pub(crate) s: nalgebra::DMatrix<f64>,
}

impl LowRank {
    /// y += U S U' x.
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        if self.columns.is_empty() {
            return;
        }
        let z = nalgebra::DVector::from_iterator(
            self.columns.len(),
            self.columns.iter().map(|c| dot(c, x)),
        );
        let t = &self.s * z;
        for (c, tk) in self.columns.iter().zip(t.iter()) {
            for (yi, ci) in y.iter_mut().zip(c) {
                *yi += tk * ci;
            }
        }
    }
}

/// The liquid's added mass `M_a = L S P` in equation space (`docs/PROTOCOL.md`, "The
/// added-mass operator"): `S` the fluid's operator (wetted pressures per unit wetted-node
/// acceleration), `L` the model's consistent pressure load (the same integration as
/// [`Model::load`]), `P` the wetted nodes' `(r, z)` accelerations taken from the equation
/// vector (a fixed DOF contributes nothing, DOFs tied by a rigid region share their equation).
/// It is dense on the wetted equations and zero elsewhere, and in general not symmetric.
#[derive(Clone, Debug, PartialEq)]
pub struct AddedMass {
    /// The equations of the wetted nodes' free DOFs, increasing.
    pub equations: Vec<usize>,
    /// `M_a` on those equations (row `i`, column `j`: equations `equations[i]`,
    /// `equations[j]`), kg.
    pub block: nalgebra::DMatrix<f64>,
}

impl AddedMass {
    /// y += c M_a x (equation space).
    pub fn mul_add(&self, c: f64, x: &[f64], y: &mut [f64]) {
        let xq = nalgebra::DVector::from_iterator(
            self.equations.len(),
            self.equations.iter().map(|&q| x[q]),
        );
        let t = &self.block * xq;
        for (&q, ti) in self.equations.iter().zip(t.iter()) {
            y[q] += c * ti;
        }
    }
}

/// The assembled model.
pub struct Model {
    /// The mesh.
    pub mesh: Mesh,
    /// Materials, indexed by `Element::material`.
    pub materials: Vec<Material>,
    /// Element formulation.
    pub formulation: Formulation,
    /// Equation of each nodal DOF (`2 node + 0` radial, `+ 1` axial); `None` when fixed.
    pub dof_equation: Vec<Option<usize>>,
    /// Sparsity pattern of the stiffness, mass and damping matrices (equation space).
    pub pattern: SymmetricPattern,
    /// Stiffness matrix values on `pattern`, N/m.
    pub stiffness: Vec<f64>,
    /// Mass matrix values on `pattern`, kg.
    pub mass: Vec<f64>,
    /// Sparse part of the damping matrix, sum over elements of alpha M_e + beta K_e.
    pub damping: Vec<f64>,
    /// Correction removing mass-proportional damping of free rigid motion.
    pub(crate) damping_correction: LowRank,
    /// Connected parts free to translate along the axis.
    pub free_parts: Vec<FreePart>,
    /// The wetted meridian (empty without a wetted group).
    pub wetted: WettedMeridian,
    /// Nodal force (equation space) per unit wetted pressure: (equation, wetted node, N/Pa).
    pressure_to_force: Vec<(usize, usize, f64)>,
    /// Force of the constant pressures and of gravity (equation space).
    pub constant_force: Vec<f64>,
    recovery: Vec<(StressRecovery, Matrix4<f64>)>,
}

struct UnionFind(Vec<usize>);
impl UnionFind {
    fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra] = rb;
        }
    }
}

impl Model {
    /// Validates the spec and assembles the model.
    pub fn new(spec: ModelSpec) -> Result<Model> {
        let ModelSpec {
            mut mesh,
            materials,
            formulation,
            mass_matrix,
            supports,
            rigid_regions,
            wetted_group,
            constant_pressures,
            gravity_z_m_s2,
        } = spec;
        if !gravity_z_m_s2.is_finite() {
            return Err(StructError::InvalidGravity(format!(
                "{gravity_z_m_s2} m/s^2 is not a finite acceleration"
            )));
        }
        mesh.validate()?;
        for m in &materials {
            m.validate()?;
        }
        for (e, el) in mesh.elements.iter().enumerate() {
            if el.material >= materials.len() {
                return Err(StructError::MissingMaterial {
                    element: e,
                    material: el.material,
                    count: materials.len(),
                });
            }
        }
        let nn = mesh.nodes_rz_m.len();
        // --- constraints
        let mut fixed = vec![false; 2 * nn];
        let axis_tol = 1e-9 * mesh.length_scale_m();
        for (i, p) in mesh.nodes_rz_m.iter().enumerate() {
            if p[0] <= axis_tol {
                fixed[2 * i] = true; // u_r = 0 on the symmetry axis
            }
        }
        for s in &supports {
            for n in mesh.group_nodes(&s.group)? {
                fixed[2 * n] |= s.fix_r;
                fixed[2 * n + 1] |= s.fix_z;
            }
        }
        let mut uf = UnionFind((0..nn).collect());
        for el in &mesh.elements {
            for k in 1..4 {
                uf.union(el.nodes[0], el.nodes[k]);
            }
        }
        // rigid regions: radial fixed, axial shared (leader = first node)
        let mut leader: Vec<Option<usize>> = vec![None; nn];
        for g in &rigid_regions {
            let nodes = mesh.group_nodes(g)?;
            let any_z_fixed = nodes.iter().any(|&n| fixed[2 * n + 1]);
            for &n in &nodes {
                fixed[2 * n] = true;
                if any_z_fixed {
                    fixed[2 * n + 1] = true;
                } else {
                    leader[n] = Some(nodes[0]);
                    uf.union(n, nodes[0]);
                }
            }
        }
        let mut dof_equation = vec![None; 2 * nn];
        let mut neq = 0;
        for n in 0..nn {
            for c in 0..2 {
                let dof = 2 * n + c;
                if fixed[dof] {
                    continue;
                }
                if c == 1 {
                    if let Some(l) = leader[n] {
                        if l != n {
                            continue; // filled below from the leader
                        }
                    }
                }
                dof_equation[dof] = Some(neq);
                neq += 1;
            }
        }
        for n in 0..nn {
            if let Some(l) = leader[n] {
                dof_equation[2 * n + 1] = dof_equation[2 * l + 1];
            }
        }
        if neq == 0 {
            return Err(StructError::NoFreeDofs);
        }
        // --- element matrices and assembly
        let mut pairs = Vec::new();
        let mut kv = Vec::new();
        let mut mv = Vec::new();
        let mut cv = Vec::new();
        let mut recovery = Vec::with_capacity(mesh.elements.len());
        // consistent body force of gravity, M g element by element (only when there is gravity)
        let mut weight: Vec<(usize, f64)> = Vec::new();
        for e in 0..mesh.elements.len() {
            let el = &mesh.elements[e];
            let mat = &materials[el.material];
            let x = mesh.element_coordinates(e);
            let d = mat.elasticity_matrix();
            let (ke, rec) = element::stiffness(&x, &d, formulation, el.is_triangle());
            let me = element::mass(&x, mat.density_kg_m3, mass_matrix);
            recovery.push((rec, d));
            let eqs: Vec<Option<usize>> = (0..8)
                .map(|k| dof_equation[2 * el.nodes[k / 2] + k % 2])
                .collect();
            if gravity_z_m_s2 != 0.0 {
                for p in 0..8 {
                    if let Some(ep) = eqs[p] {
                        let f: f64 = (0..4).map(|b| me[(p, 2 * b + 1)]).sum();
                        weight.push((ep, f * gravity_z_m_s2));
                    }
                }
            }
            for p in 0..8 {
                let Some(ep) = eqs[p] else { continue };
                for q in 0..8 {
                    let Some(eq) = eqs[q] else { continue };
                    if ep >= eq {
                        pairs.push((ep, eq));
                        kv.push(ke[(p, q)]);
                        mv.push(me[(p, q)]);
                        cv.push(
                            mat.rayleigh_alpha_per_s * me[(p, q)]
                                + mat.rayleigh_beta_s * ke[(p, q)],
                        );
                    }
                }
            }
        }
        let pattern = SymmetricPattern::new(neq, &pairs)?;
        let stiffness = pattern.assemble(&kv)?;
        let mass = pattern.assemble(&mv)?;
        let damping = pattern.assemble(&cv)?;
        drop((pairs, kv, mv, cv));
        // --- free parts
        let mut part_z_fixed: HashMap<usize, bool> = HashMap::new();
        for n in 0..nn {
            let root = uf.find(n);
            *part_z_fixed.entry(root).or_insert(false) |= fixed[2 * n + 1];
        }
        let mut roots: Vec<usize> = part_z_fixed
            .iter()
            .filter(|(_, &f)| !f)
            .map(|(&r, _)| r)
            .collect();
        roots.sort_unstable();
        let mut free_parts = Vec::new();
        let mut damping_correction = LowRank::default();
        let mut corr_blocks = Vec::new();
        for root in roots {
            let nodes: Vec<usize> = (0..nn).filter(|&n| uf.find(n) == root).collect();
            let mut eqs: Vec<usize> = nodes
                .iter()
                .filter_map(|&n| dof_equation[2 * n + 1])
                .collect();
            eqs.sort_unstable();
            eqs.dedup();
            let mut phi = vec![0.0; neq];
            for &q in &eqs {
                phi[q] = 1.0;
            }
            let mut g = vec![0.0; neq];
            pattern.mul(&mass, &phi, &mut g);
            let m = dot(&phi, &g);
            let mut w = vec![0.0; neq];
            pattern.mul(&damping, &phi, &mut w);
            let c = dot(&phi, &w);
            if c > 0.0 {
                damping_correction.columns.push(w);
                damping_correction.columns.push(g);
                corr_blocks.push((m, c));
            }
            free_parts.push(FreePart {
                node: nodes[0],
                axial_equations: eqs,
                mass_kg: m,
            });
        }
        let k = damping_correction.columns.len();
        damping_correction.s = nalgebra::DMatrix::zeros(k, k);
        for (b, &(m, c)) in corr_blocks.iter().enumerate() {
            let i = 2 * b;
            damping_correction.s[(i, i + 1)] = -1.0 / m;
            damping_correction.s[(i + 1, i)] = -1.0 / m;
            damping_correction.s[(i + 1, i + 1)] = c / (m * m);
        }
        // --- edges: orientation from the owning element
        let mut edge_owner: HashMap<(usize, usize), [usize; 2]> = HashMap::new();
        for el in &mesh.elements {
            let corners: Vec<usize> = if el.is_triangle() {
                el.nodes[..3].to_vec()
            } else {
                el.nodes.to_vec()
            };
            for k in 0..corners.len() {
                let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
                // reversed element edge: outward normal is (-dz, dr)
                edge_owner.insert((a.min(b), a.max(b)), [b, a]);
            }
        }
        let orient = |group: &str, edges: &[[usize; 2]]| -> Result<Vec<[usize; 2]>> {
            edges
                .iter()
                .map(|&[a, b]| {
                    edge_owner.get(&(a.min(b), a.max(b))).copied().ok_or(
                        StructError::EdgeNotOnElement {
                            group: group.to_string(),
                            a,
                            b,
                        },
                    )
                })
                .collect()
        };
        let mut model = Model {
            mesh,
            materials,
            formulation,
            dof_equation,
            pattern,
            stiffness,
            mass,
            damping,
            damping_correction,
            free_parts,
            wetted: WettedMeridian::default(),
            pressure_to_force: Vec::new(),
            constant_force: vec![0.0; neq],
            recovery,
        };
        if let Some(g) = wetted_group {
            let edges = orient(&g, model.mesh.group_edges(&g)?)?;
            model.wetted = chain(&model.mesh, &edges);
            let mut p2f = Vec::new();
            for &[ia, ib] in &model.wetted.edges {
                let (na, nb) = (
                    model.wetted.structure_nodes[ia],
                    model.wetted.structure_nodes[ib],
                );
                let c = edge_coefficients(&model.mesh, na, nb);
                let (a, b) = (model.mesh.nodes_rz_m[na], model.mesh.nodes_rz_m[nb]);
                let nvec = [-(b[1] - a[1]), b[0] - a[0]]; // L times outward normal
                for (li, ni) in [(0, na), (1, nb)] {
                    for (lj, wj) in [(0, ia), (1, ib)] {
                        for comp in 0..2 {
                            if let Some(q) = model.dof_equation[2 * ni + comp] {
                                p2f.push((q, wj, -c[li][lj] * nvec[comp]));
                            }
                        }
                    }
                }
            }
            model.pressure_to_force = p2f;
        }
        for (q, f) in weight {
            model.constant_force[q] += f;
        }
        for cp in &constant_pressures {
            let edges = orient(&cp.group, model.mesh.group_edges(&cp.group)?)?;
            let f = model.uniform_pressure_force(&edges, cp.pressure_pa);
            for (a, b) in model.constant_force.iter_mut().zip(f) {
                *a += b;
            }
        }
        Ok(model)
    }

    /// Number of equations (free DOFs).
    pub fn equations(&self) -> usize {
        self.pattern.n()
    }

    /// Consistent nodal forces (equation space) of a uniform pressure on oriented edges.
    fn uniform_pressure_force(&self, edges: &[[usize; 2]], pressure_pa: f64) -> Vec<f64> {
        let mut f = vec![0.0; self.equations()];
        for &[na, nb] in edges {
            let c = edge_coefficients(&self.mesh, na, nb);
            let (a, b) = (self.mesh.nodes_rz_m[na], self.mesh.nodes_rz_m[nb]);
            let nvec = [-(b[1] - a[1]), b[0] - a[0]];
            for (li, ni) in [(0, na), (1, nb)] {
                let w = c[li][0] + c[li][1];
                for comp in 0..2 {
                    if let Some(q) = self.dof_equation[2 * ni + comp] {
                        f[q] -= pressure_pa * w * nvec[comp];
                    }
                }
            }
        }
        f
    }

    /// Total load (equation space) for the wetted nodal pressures: constant pressures plus the
    /// consistent nodal forces of the wetted pressures (acting along minus the outward normal).
    pub fn load(&self, wetted_pressures_pa: &[f64]) -> Result<Vec<f64>> {
        if wetted_pressures_pa.len() != self.wetted.nodes_rz_m.len() {
            return Err(StructError::PressureLength {
                expected: self.wetted.nodes_rz_m.len(),
                got: wetted_pressures_pa.len(),
            });
        }
        if let Some(i) = wetted_pressures_pa.iter().position(|p| !p.is_finite()) {
            return Err(StructError::NonFinitePressure {
                index: i,
                value: wetted_pressures_pa[i],
            });
        }
        let mut f = self.constant_force.clone();
        for &(q, w, c) in &self.pressure_to_force {
            f[q] += c * wetted_pressures_pa[w];
        }
        Ok(f)
    }

    /// Nodal values (r, z) of an equation-space vector (fixed DOFs are zero).
    pub fn expand(&self, x: &[f64]) -> Vec<[f64; 2]> {
        (0..self.mesh.nodes_rz_m.len())
            .map(|n| {
                let g = |c: usize| self.dof_equation[2 * n + c].map_or(0.0, |q| x[q]);
                [g(0), g(1)]
            })
            .collect()
    }

    /// Equation-space vector of nodal values (fixed DOFs ignored; tied DOFs take the last).
    pub fn restrict(&self, nodal: &[[f64; 2]]) -> Vec<f64> {
        let mut x = vec![0.0; self.equations()];
        for (n, v) in nodal.iter().enumerate() {
            for c in 0..2 {
                if let Some(q) = self.dof_equation[2 * n + c] {
                    x[q] = v[c];
                }
            }
        }
        x
    }

    /// y = C' x (sparse Rayleigh damping with the free-part correction).
    pub fn damping_mul(&self, x: &[f64], y: &mut [f64]) {
        self.pattern.mul(&self.damping, x, y);
        self.damping_correction.mul_add(x, y);
    }

    /// Axial-translation vector of a free part.
    pub fn rigid_mode(&self, part: &FreePart) -> Vec<f64> {
        let mut phi = vec![0.0; self.equations()];
        for &q in &part.axial_equations {
            phi[q] = 1.0;
        }
        phi
    }

    /// Static solution `K u = f`. A free part must carry no net axial load (otherwise
    /// `UnconstrainedStatic`); its solution is the one with no rigid axial displacement of the
    /// part's centre of mass.
    pub fn static_solve(&self, f: &[f64]) -> Result<Vec<f64>> {
        let mut k = self.stiffness.clone();
        let mut parts = Vec::new();
        for (ip, part) in self.free_parts.iter().enumerate() {
            let phi = self.rigid_mode(part);
            let net = dot(&phi, f);
            let gross: f64 = part.axial_equations.iter().map(|&q| f[q].abs()).sum();
            if net.abs() > 1e-9 * gross.max(f64::MIN_POSITIVE) {
                return Err(StructError::UnconstrainedStatic {
                    part: ip,
                    node: part.node,
                    net_force_n: net,
                });
            }
            // a spring on one axial equation removes the singularity; it carries no force.
            let q = part.axial_equations[0];
            let pos = self.pattern.diagonal_position(q);
            k[pos] += k[pos].abs().max(f64::MIN_POSITIVE);
            parts.push(phi);
        }
        let fac = self
            .pattern
            .factorise(&k, "stiffness matrix (static solve)")?;
        let mut u = f.to_vec();
        fac.solve_in_place(&mut u);
        for (phi, part) in parts.iter().zip(&self.free_parts) {
            let mut g = vec![0.0; self.equations()];
            self.pattern.mul(&self.mass, phi, &mut g);
            let shift = dot(&g, &u) / part.mass_kg;
            for (ui, p) in u.iter_mut().zip(phi) {
                *ui -= shift * p;
            }
        }
        Ok(u)
    }

    /// The equations of the wetted nodes' free DOFs, increasing (where the added mass acts).
    pub fn wetted_equations(&self) -> Vec<usize> {
        let mut eqs: Vec<usize> = self
            .wetted
            .structure_nodes
            .iter()
            .flat_map(|&n| [2 * n, 2 * n + 1])
            .filter_map(|dof| self.dof_equation[dof])
            .collect();
        eqs.sort_unstable();
        eqs.dedup();
        eqs
    }

    /// The added mass `M_a = L S P` of the liquid's operator `s` (`n` rows by `2 n` columns,
    /// row-major, Pa per m/s^2, `n` wetted nodes in wetted order: the pressure at node `i` is
    /// `loads_i - sum_j (s[i 2n + 2j] a_r,j + s[i 2n + 2j + 1] a_z,j)`), so that the wetted
    /// pressure load of `loads - S a` is `L loads - M_a a`.
    pub fn added_mass(&self, s: &[f64]) -> Result<AddedMass> {
        let n = self.wetted.nodes_rz_m.len();
        if n == 0 {
            return Err(StructError::AddedMass(
                "the model has no wetted surface".into(),
            ));
        }
        if s.len() != 2 * n * n {
            return Err(StructError::AddedMass(format!(
                "{} values for {n} wetted nodes (expected {n} x {} = {})",
                s.len(),
                2 * n,
                2 * n * n
            )));
        }
        if let Some(k) = s.iter().position(|v| !v.is_finite()) {
            return Err(StructError::AddedMass(format!(
                "entry {k} (row {}, column {}) is {}",
                k / (2 * n),
                k % (2 * n),
                s[k]
            )));
        }
        let equations = self.wetted_equations();
        let m = equations.len();
        let mut local = HashMap::with_capacity(m);
        for (i, &q) in equations.iter().enumerate() {
            local.insert(q, i);
        }
        // S P: pressure at wetted node i per unit acceleration of equation equations[c]
        let mut sp = nalgebra::DMatrix::<f64>::zeros(n, m);
        for (j, &node) in self.wetted.structure_nodes.iter().enumerate() {
            for k in 0..2 {
                if let Some(q) = self.dof_equation[2 * node + k] {
                    let c = local[&q];
                    for i in 0..n {
                        sp[(i, c)] += s[i * 2 * n + 2 * j + k];
                    }
                }
            }
        }
        // L (S P): the load integration of those pressures, row by row
        let mut block = nalgebra::DMatrix::<f64>::zeros(m, m);
        for &(q, w, c) in &self.pressure_to_force {
            let r = local[&q];
            for col in 0..m {
                block[(r, col)] += c * sp[(w, col)];
            }
        }
        Ok(AddedMass { equations, block })
    }

    /// Adds a **symmetric** added mass to the mass matrix (`M + M_a`, e.g. a reference model
    /// or a liquid mass that does not change): the sparsity pattern is extended by the dense
    /// wetted block and analysed again (symbolic Cholesky), the stiffness and damping keep
    /// their values. The free parts' masses and damping correction stay those of the
    /// structure alone. Refused if the block is not symmetric to round-off.
    pub fn augment_mass(&mut self, added: &AddedMass) -> Result<()> {
        let b = &added.block;
        let scale = b.amax();
        let m = added.equations.len();
        for i in 0..m {
            for j in 0..i {
                if (b[(i, j)] - b[(j, i)]).abs() > 1e-12 * scale {
                    return Err(StructError::AddedMass(format!(
                        "a mass matrix must be symmetric: entries ({i}, {j}) = {:e} and ({j}, {i}) = {:e}",
                        b[(i, j)],
                        b[(j, i)]
                    )));
                }
            }
        }
        let mut pairs = self.pattern.entries();
        let old = pairs.len();
        let mut extra = Vec::new();
        for i in 0..m {
            for j in 0..m {
                let (qi, qj) = (added.equations[i], added.equations[j]);
                if qi >= qj {
                    pairs.push((qi, qj));
                    extra.push(if i == j {
                        b[(i, i)]
                    } else {
                        0.5 * (b[(i, j)] + b[(j, i)])
                    });
                }
            }
        }
        let pattern = SymmetricPattern::new(self.equations(), &pairs)?;
        let with = |vals: &[f64], tail: &[f64]| -> Result<Vec<f64>> {
            let mut c = vals.to_vec();
            c.extend_from_slice(tail);
            pattern.assemble(&c)
        };
        let zeros = vec![0.0; pairs.len() - old];
        self.stiffness = with(&self.stiffness, &zeros)?;
        self.damping = with(&self.damping, &zeros)?;
        self.mass = with(&self.mass, &extra)?;
        self.pattern = pattern;
        Ok(())
    }

    /// Factorisation of the mass matrix (consistent initial acceleration).
    pub fn factorise_mass(&self) -> Result<Factorisation> {
        self.pattern.factorise(&self.mass, "mass matrix")
    }

    /// Stresses `[s_rr, s_zz, s_tt, s_rz]` (Pa) at each element centre.
    pub fn element_stresses(&self, nodal_displacement_m: &[[f64; 2]]) -> Vec<[f64; 4]> {
        self.mesh
            .elements
            .iter()
            .zip(&self.recovery)
            .map(|(el, (rec, d))| {
                let ue =
                    element::Vector8::from_fn(|k, _| nodal_displacement_m[el.nodes[k / 2]][k % 2]);
                let s = d * (rec.strain_at_centre * ue);
                [s[0], s[1], s[2], s[3]]
            })
            .collect()
    }

    /// Displacements of chosen nodes (a probe history is a sequence of these).
    pub fn probe(&self, u_eq: &[f64], nodes: &[usize]) -> Vec<[f64; 2]> {
        nodes
            .iter()
            .map(|&n| {
                let g = |c: usize| self.dof_equation[2 * n + c].map_or(0.0, |q| u_eq[q]);
                [g(0), g(1)]
            })
            .collect()
    }
}

/// 2 pi int_0^1 N_i N_j r ds over an edge (times its length is taken by the normal vector).
fn edge_coefficients(mesh: &Mesh, na: usize, nb: usize) -> [[f64; 2]; 2] {
    let (ra, rb) = (mesh.nodes_rz_m[na][0], mesh.nodes_rz_m[nb][0]);
    let d = 2.0 * PI * (ra + rb) / 12.0;
    [
        [2.0 * PI * (ra / 4.0 + rb / 12.0), d],
        [d, 2.0 * PI * (ra / 12.0 + rb / 4.0)],
    ]
}

/// Orders oriented edges into chains and numbers their nodes in chain order.
fn chain(mesh: &Mesh, edges: &[[usize; 2]]) -> WettedMeridian {
    let mut from: HashMap<usize, Vec<usize>> = HashMap::new();
    let mut is_target = std::collections::HashSet::new();
    for (k, e) in edges.iter().enumerate() {
        from.entry(e[0]).or_default().push(k);
        is_target.insert(e[1]);
    }
    let mut used = vec![false; edges.len()];
    let mut order: Vec<usize> = Vec::new();
    let mut starts: Vec<usize> = edges
        .iter()
        .map(|e| e[0])
        .filter(|n| !is_target.contains(n))
        .collect();
    starts.extend(edges.iter().map(|e| e[0]));
    let mut index: HashMap<usize, usize> = HashMap::new();
    let mut ws = WettedMeridian::default();
    let mut add = |n: usize, ws: &mut WettedMeridian| -> usize {
        *index.entry(n).or_insert_with(|| {
            ws.structure_nodes.push(n);
            ws.nodes_rz_m.push(mesh.nodes_rz_m[n]);
            ws.structure_nodes.len() - 1
        })
    };
    for s in starts {
        let mut cur = s;
        while let Some(k) = from
            .get(&cur)
            .and_then(|ks| ks.iter().copied().find(|&k| !used[k]))
        {
            used[k] = true;
            order.push(k);
            let a = add(edges[k][0], &mut ws);
            let b = add(edges[k][1], &mut ws);
            ws.edges.push([a, b]);
            cur = edges[k][1];
        }
    }
    ws
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{InitialState, TimeScheme, TransientSolver};
    use crate::mesh::SphereMesh;

    fn sphere_spec(gravity: f64) -> ModelSpec {
        let mesh = SphereMesh {
            inner_radius_m: 0.9,
            outer_radius_m: 1.0,
            circumferential_elements: 12,
            thickness_elements: 2,
            centre_z_m: 0.5,
        }
        .generate()
        .unwrap();
        let mat = Material::isotropic("steel", 200e9, 0.3, 7850.0);
        let mut spec = ModelSpec::new(mesh, vec![mat]);
        spec.wetted_group = Some("outer".into());
        spec.gravity_z_m_s2 = gravity;
        spec
    }

    #[test]
    fn gravity_is_the_weight_and_a_free_body_falls_at_g_without_deforming() {
        let g = -9.81;
        let model = Model::new(sphere_spec(g)).unwrap();
        // the consistent body force sums to the weight, along z only
        let mass: f64 = (0..model.mesh.elements.len())
            .map(|e| 7850.0 * element::volume(&model.mesh.element_coordinates(e)))
            .sum();
        let phi = model.rigid_mode(&model.free_parts[0]);
        let fz = dot(&phi, &model.constant_force);
        assert!(
            (fz - mass * g).abs() < 1e-10 * (mass * g).abs(),
            "{fz} {}",
            mass * g
        );
        assert!((model.free_parts[0].mass_kg - mass).abs() < 1e-10 * mass);
        let radial: f64 = model
            .expand(&model.constant_force)
            .iter()
            .map(|f| f[0].abs())
            .sum();
        assert!(radial < 1e-9 * fz.abs(), "radial body force {radial}");
        // no gravity costs nothing: no body force at all
        let none = Model::new(sphere_spec(0.0)).unwrap();
        assert!(none.constant_force.iter().all(|&f| f == 0.0));
        // released from rest, unloaded otherwise: every node accelerates at g and the free
        // body falls as a whole (the effective matrix is SPD although K is singular)
        let n_wet = model.wetted.nodes_rz_m.len();
        let mut s = TransientSolver::new(
            model,
            TimeScheme::AverageAcceleration,
            &vec![0.0; n_wet],
            InitialState::Rest,
        )
        .unwrap();
        let dt = 1e-3;
        for _ in 0..10 {
            s.advance_with_load(dt, s.model().load(&vec![0.0; n_wet]).unwrap())
                .unwrap();
        }
        let t = 10.0 * dt;
        let k = s.kinematics();
        let nodal = s.nodal_displacements_m();
        for (n, u) in nodal.iter().enumerate() {
            assert!(u[0].abs() < 1e-12, "node {n}: u_r = {}", u[0]);
            assert!(
                (u[1] - 0.5 * g * t * t).abs() < 1e-9 * (0.5 * g * t * t).abs(),
                "node {n}: u_z = {} m, expected {}",
                u[1],
                0.5 * g * t * t
            );
        }
        for (q, &a) in k.a.iter().enumerate() {
            let expected = if phi[q] == 1.0 { g } else { 0.0 };
            assert!((a - expected).abs() < 1e-9, "equation {q}: a = {a}");
        }
    }
}
