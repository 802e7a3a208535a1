//! An assembled shell model: element matrices, supports (fixed or prescribed DOFs), point and
//! surface loads (consistent nodal loads), the sparse linear static solve (faer Cholesky
//! through [`crate::sparse::SymmetricPattern`]) and natural modes by subspace iteration.

use super::element::{
    element_mass, element_stiffness_with, element_surface_load, ElementGeometry, MassKind,
    TriangleKind, DEFAULT_DRILLING_FACTOR,
};
use super::material::ShellSection;
use super::mesh::ShellMesh;
use super::{ShellError, ShellResult};
use crate::sparse::{dot, SymmetricPattern};
use nalgebra::DMatrix;
use std::collections::BTreeMap;

/// Degrees of freedom per node.
pub const DOFS_PER_NODE: usize = 6;

/// A nodal degree of freedom (global frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Dof {
    /// Translation along x.
    Ux = 0,
    /// Translation along y.
    Uy = 1,
    /// Translation along z.
    Uz = 2,
    /// Rotation about x.
    Rx = 3,
    /// Rotation about y.
    Ry = 4,
    /// Rotation about z.
    Rz = 5,
}

impl Dof {
    /// All six.
    pub const ALL: [Dof; 6] = [Dof::Ux, Dof::Uy, Dof::Uz, Dof::Rx, Dof::Ry, Dof::Rz];
    /// The translations.
    pub const TRANSLATIONS: [Dof; 3] = [Dof::Ux, Dof::Uy, Dof::Uz];
    /// The rotations.
    pub const ROTATIONS: [Dof; 3] = [Dof::Rx, Dof::Ry, Dof::Rz];

    /// Translation along global axis `k` (0, 1, 2).
    pub fn translation(k: usize) -> Dof {
        Dof::TRANSLATIONS[k % 3]
    }
    /// Rotation about global axis `k` (0, 1, 2).
    pub fn rotation(k: usize) -> Dof {
        Dof::ROTATIONS[k % 3]
    }
}

/// Model options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShellOptions {
    /// Drilling penalty factor (see [`super::element`]).
    pub drilling_factor: f64,
    /// Mass matrix kind.
    pub mass: MassKind,
    /// Formulation of the 3-node cells.
    pub triangle: TriangleKind,
}

impl Default for ShellOptions {
    fn default() -> Self {
        ShellOptions {
            drilling_factor: DEFAULT_DRILLING_FACTOR,
            mass: MassKind::Consistent,
            triangle: TriangleKind::default(),
        }
    }
}

/// Prescribed nodal DOFs (value 0 for a support).
#[derive(Clone, Debug, Default)]
pub struct Supports {
    prescribed: BTreeMap<usize, f64>,
}

impl Supports {
    /// No supports.
    pub fn new() -> Self {
        Self::default()
    }

    /// Fixes `dofs` (to zero) on every node of `nodes`.
    pub fn fix(&mut self, nodes: &[usize], dofs: &[Dof]) -> &mut Self {
        for &n in nodes {
            for &d in dofs {
                self.prescribed.insert(DOFS_PER_NODE * n + d as usize, 0.0);
            }
        }
        self
    }

    /// Clamps the nodes (all six DOFs fixed).
    pub fn clamp(&mut self, nodes: &[usize]) -> &mut Self {
        self.fix(nodes, &Dof::ALL)
    }

    /// Symmetry about the plane normal to global axis `axis` (0, 1, 2) through the nodes: the
    /// translation along the axis and the two rotations about the in-plane axes fixed.
    pub fn symmetry(&mut self, nodes: &[usize], axis: usize) -> &mut Self {
        let dofs = [
            Dof::translation(axis),
            Dof::rotation(axis + 1),
            Dof::rotation(axis + 2),
        ];
        self.fix(nodes, &dofs)
    }

    /// Prescribes one DOF of one node.
    pub fn prescribe(&mut self, node: usize, dof: Dof, value: f64) -> &mut Self {
        self.prescribed
            .insert(DOFS_PER_NODE * node + dof as usize, value);
        self
    }

    /// Number of prescribed DOFs.
    pub fn len(&self) -> usize {
        self.prescribed.len()
    }

    /// No DOF prescribed.
    pub fn is_empty(&self) -> bool {
        self.prescribed.is_empty()
    }
}

/// Loads: nodal forces and moments, surface tractions and pressures on cells.
#[derive(Clone, Debug, Default)]
pub struct ShellLoads {
    nodal: Vec<(usize, [f64; 6])>,
    surface: Vec<(usize, [f64; 3], f64)>,
}

impl ShellLoads {
    /// No loads.
    pub fn new() -> Self {
        Self::default()
    }

    /// A point force (N) at a node.
    pub fn force(&mut self, node: usize, force_n: [f64; 3]) -> &mut Self {
        self.nodal
            .push((node, [force_n[0], force_n[1], force_n[2], 0.0, 0.0, 0.0]));
        self
    }

    /// A point moment (N m) at a node.
    pub fn moment(&mut self, node: usize, moment_n_m: [f64; 3]) -> &mut Self {
        self.nodal.push((
            node,
            [0.0, 0.0, 0.0, moment_n_m[0], moment_n_m[1], moment_n_m[2]],
        ));
        self
    }

    /// A uniform surface traction (force per mid-surface area, Pa, global components) on
    /// the given cells (e.g. a self weight per area).
    pub fn traction(
        &mut self,
        cells: impl IntoIterator<Item = usize>,
        traction_pa: [f64; 3],
    ) -> &mut Self {
        for c in cells {
            self.surface.push((c, traction_pa, 0.0));
        }
        self
    }

    /// A uniform pressure (Pa) on the given cells, acting against each cell's normal
    /// `g_r x g_s` (the side the directors point to is loaded: force `-p n dA`).
    pub fn pressure(
        &mut self,
        cells: impl IntoIterator<Item = usize>,
        pressure_pa: f64,
    ) -> &mut Self {
        for c in cells {
            self.surface.push((c, [0.0; 3], pressure_pa));
        }
        self
    }
}

/// A static solution.
#[derive(Clone, Debug)]
pub struct ShellSolution {
    /// Nodal displacements (m) and rotations (rad), global frame.
    pub displacements: Vec<[f64; 6]>,
}

/// One natural mode.
#[derive(Clone, Debug)]
pub struct ShellMode {
    /// Angular frequency, rad/s.
    pub omega_rad_s: f64,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Mass-normalised nodal shape.
    pub shape: Vec<[f64; 6]>,
}

/// An assembled shell model (element matrices computed once).
pub struct ShellModel {
    /// The mesh.
    pub mesh: ShellMesh,
    /// Sections, indexed by `mesh.cell_sections`.
    pub sections: Vec<ShellSection>,
    /// Options.
    pub options: ShellOptions,
    stiffness: Vec<DMatrix<f64>>,
    mass: Vec<DMatrix<f64>>,
}

/// Free-equation numbering and the assembled free-free matrices (lower triangles on one
/// pattern): what the transient solver ([`super::transient`]) steps.
pub struct Assembled {
    /// Equation of each global DOF (`6 node + dof`), `None` when prescribed.
    pub free: Vec<Option<usize>>,
    /// The common sparsity pattern (symbolic Cholesky done).
    pub pattern: SymmetricPattern,
    /// Stiffness values.
    pub k: Vec<f64>,
    /// Mass values.
    pub m: Vec<f64>,
    /// Rayleigh damping values, `sum_e alpha_s M_e + beta_s K_e` with the coefficients of
    /// each element's section.
    pub c: Vec<f64>,
}

impl ShellModel {
    /// Validates the mesh and sections and computes every element's stiffness and mass.
    pub fn new(
        mesh: ShellMesh,
        sections: Vec<ShellSection>,
        options: ShellOptions,
    ) -> ShellResult<Self> {
        let nn = mesh.nodes.len();
        if mesh.cell_sections.len() != mesh.cells.len() {
            return Err(ShellError::InvalidGenerator(format!(
                "{} cell sections for {} cells",
                mesh.cell_sections.len(),
                mesh.cells.len()
            )));
        }
        if mesh.directors.len() != nn {
            return Err(ShellError::InvalidGenerator(format!(
                "{} directors for {nn} nodes",
                mesh.directors.len()
            )));
        }
        for s in &sections {
            s.validate()?;
        }
        let mut used = vec![false; nn];
        let mut stiffness = Vec::with_capacity(mesh.cells.len());
        let mut mass = Vec::with_capacity(mesh.cells.len());
        for (e, cell) in mesh.cells.iter().enumerate() {
            let sec = mesh.cell_sections[e];
            let section = sections.get(sec).ok_or(ShellError::MissingSection {
                element: e,
                section: sec,
                count: sections.len(),
            })?;
            for &k in cell.nodes() {
                if k >= nn {
                    return Err(ShellError::NodeOutOfRange {
                        element: e,
                        node: k,
                        node_count: nn,
                    });
                }
                used[k] = true;
            }
            let coords: Vec<[f64; 3]> = cell.nodes().iter().map(|&k| mesh.nodes[k]).collect();
            let dirs: Vec<[f64; 3]> = cell.nodes().iter().map(|&k| mesh.directors[k]).collect();
            let geom = ElementGeometry {
                element: e,
                coords: &coords,
                directors: &dirs,
            };
            stiffness.push(element_stiffness_with(
                &geom,
                section,
                options.drilling_factor,
                options.triangle,
            )?);
            mass.push(element_mass(&geom, section, options.mass)?);
        }
        if let Some(node) = used.iter().position(|u| !u) {
            return Err(ShellError::OrphanNode { node });
        }
        Ok(ShellModel {
            mesh,
            sections,
            options,
            stiffness,
            mass,
        })
    }

    /// Number of DOFs (6 per node).
    pub fn dofs(&self) -> usize {
        DOFS_PER_NODE * self.mesh.nodes.len()
    }

    fn element_dofs(&self, e: usize) -> Vec<usize> {
        self.mesh.cells[e]
            .nodes()
            .iter()
            .flat_map(|&n| (0..DOFS_PER_NODE).map(move |d| DOFS_PER_NODE * n + d))
            .collect()
    }

    /// The element stiffness matrix of cell `e` (global frame).
    pub fn element_stiffness(&self, e: usize) -> &DMatrix<f64> {
        &self.stiffness[e]
    }

    /// Dense global mass matrix (all DOFs; for checks on small meshes).
    pub fn dense_mass(&self) -> DMatrix<f64> {
        self.dense(&self.mass)
    }

    /// Dense global stiffness matrix (all DOFs; for checks on small meshes).
    pub fn dense_stiffness(&self) -> DMatrix<f64> {
        self.dense(&self.stiffness)
    }

    fn dense(&self, mats: &[DMatrix<f64>]) -> DMatrix<f64> {
        let n = self.dofs();
        let mut a = DMatrix::zeros(n, n);
        for (e, me) in mats.iter().enumerate() {
            let d = self.element_dofs(e);
            for (i, &gi) in d.iter().enumerate() {
                for (j, &gj) in d.iter().enumerate() {
                    a[(gi, gj)] += me[(i, j)];
                }
            }
        }
        a
    }

    /// The global load vector (6 per node) of `loads`.
    pub fn load_vector(&self, loads: &ShellLoads) -> ShellResult<Vec<f64>> {
        let nn = self.mesh.nodes.len();
        let mut f = vec![0.0; self.dofs()];
        for (node, v) in &loads.nodal {
            if *node >= nn {
                return Err(ShellError::NoSuchNode {
                    node: *node,
                    node_count: nn,
                });
            }
            if !v.iter().all(|x| x.is_finite()) {
                return Err(ShellError::NonFinite {
                    what: format!("the load at node {node}"),
                });
            }
            for d in 0..DOFS_PER_NODE {
                f[DOFS_PER_NODE * node + d] += v[d];
            }
        }
        for &(cell, q, p) in &loads.surface {
            let c = self
                .mesh
                .cells
                .get(cell)
                .ok_or_else(|| ShellError::BadElement {
                    element: cell,
                    detail: format!(
                        "a surface load on a cell that does not exist ({} cells)",
                        self.mesh.cells.len()
                    ),
                })?;
            if !(q.iter().all(|x| x.is_finite()) && p.is_finite()) {
                return Err(ShellError::NonFinite {
                    what: format!("the surface load on cell {cell}"),
                });
            }
            let coords: Vec<[f64; 3]> = c.nodes().iter().map(|&k| self.mesh.nodes[k]).collect();
            let dirs: Vec<[f64; 3]> = c.nodes().iter().map(|&k| self.mesh.directors[k]).collect();
            let fe = element_surface_load(
                &ElementGeometry {
                    element: cell,
                    coords: &coords,
                    directors: &dirs,
                },
                q,
                p,
            )?;
            for (i, g) in self.element_dofs(cell).into_iter().enumerate() {
                f[g] += fe[i];
            }
        }
        Ok(f)
    }

    fn prescribed(&self, supports: &Supports) -> ShellResult<Vec<Option<f64>>> {
        let n = self.dofs();
        let mut pres = vec![None; n];
        for (&g, &v) in &supports.prescribed {
            if g >= n {
                return Err(ShellError::NoSuchNode {
                    node: g / DOFS_PER_NODE,
                    node_count: self.mesh.nodes.len(),
                });
            }
            if !v.is_finite() {
                return Err(ShellError::NonFinite {
                    what: format!(
                        "the prescribed value of DOF {} of node {}",
                        g % DOFS_PER_NODE,
                        g / DOFS_PER_NODE
                    ),
                });
            }
            pres[g] = Some(v);
        }
        Ok(pres)
    }

    /// The free-free stiffness, mass and Rayleigh damping with `supports` (every prescribed
    /// DOF removed; prescribed values other than zero are refused).
    pub fn assemble_free(&self, supports: &Supports) -> ShellResult<Assembled> {
        let pres = self.prescribed(supports)?;
        if let Some(g) = pres.iter().position(|p| matches!(p, Some(v) if *v != 0.0)) {
            return Err(ShellError::Transient(format!(
                "supports are fixed at zero in a transient run, but DOF {} of node {} is prescribed to {}",
                g % DOFS_PER_NODE,
                g / DOFS_PER_NODE,
                pres[g].unwrap_or(0.0)
            )));
        }
        self.assemble(&pres)
    }

    /// The global DOFs of cell `e` (6 per node, in the cell's node order).
    pub fn cell_dofs(&self, e: usize) -> Vec<usize> {
        self.element_dofs(e)
    }

    fn assemble(&self, pres: &[Option<f64>]) -> ShellResult<Assembled> {
        let mut free = vec![None; pres.len()];
        let mut count = 0;
        for (g, p) in pres.iter().enumerate() {
            if p.is_none() {
                free[g] = Some(count);
                count += 1;
            }
        }
        if count == 0 {
            return Err(ShellError::NoFreeDofs);
        }
        let mut pairs = Vec::new();
        let mut kv = Vec::new();
        let mut mv = Vec::new();
        let mut cv = Vec::new();
        for e in 0..self.mesh.cells.len() {
            let sec = &self.sections[self.mesh.cell_sections[e]];
            let (alpha, beta) = (sec.rayleigh_alpha_per_s, sec.rayleigh_beta_s);
            let d = self.element_dofs(e);
            for (i, &gi) in d.iter().enumerate() {
                let Some(fi) = free[gi] else { continue };
                for (j, &gj) in d.iter().enumerate() {
                    let Some(fj) = free[gj] else { continue };
                    if fi >= fj {
                        pairs.push((fi, fj));
                        kv.push(self.stiffness[e][(i, j)]);
                        mv.push(self.mass[e][(i, j)]);
                        cv.push(alpha * self.mass[e][(i, j)] + beta * self.stiffness[e][(i, j)]);
                    }
                }
            }
        }
        let pattern = SymmetricPattern::new(count, &pairs)?;
        let k = pattern.assemble(&kv)?;
        let m = pattern.assemble(&mv)?;
        let c = pattern.assemble(&cv)?;
        Ok(Assembled {
            free,
            pattern,
            k,
            m,
            c,
        })
    }

    /// Linear static solution under `loads` with `supports` (prescribed values imposed).
    pub fn solve_static(
        &self,
        supports: &Supports,
        loads: &ShellLoads,
    ) -> ShellResult<ShellSolution> {
        let pres = self.prescribed(supports)?;
        let asm = self.assemble(&pres)?;
        let f = self.load_vector(loads)?;
        let n = asm.pattern.n();
        let mut rhs = vec![0.0; n];
        for (g, fr) in asm.free.iter().enumerate() {
            if let Some(i) = fr {
                rhs[*i] = f[g];
            }
        }
        if pres.iter().any(|p| matches!(p, Some(v) if *v != 0.0)) {
            for e in 0..self.mesh.cells.len() {
                let d = self.element_dofs(e);
                for (i, &gi) in d.iter().enumerate() {
                    let Some(fi) = asm.free[gi] else { continue };
                    for (j, &gj) in d.iter().enumerate() {
                        if let Some(v) = pres[gj] {
                            rhs[fi] -= self.stiffness[e][(i, j)] * v;
                        }
                    }
                }
            }
        }
        let fac = asm.pattern.factorise(&asm.k, "shell stiffness")?;
        fac.solve_in_place(&mut rhs);
        let mut u = vec![[0.0; 6]; self.mesh.nodes.len()];
        for (g, fr) in asm.free.iter().enumerate() {
            u[g / DOFS_PER_NODE][g % DOFS_PER_NODE] = match fr {
                Some(i) => rhs[*i],
                None => pres[g].unwrap_or(0.0),
            };
        }
        Ok(ShellSolution { displacements: u })
    }

    /// The lowest `count` natural modes with `supports` (prescribed values taken as zero),
    /// by subspace iteration (Bathe) with the sparse Cholesky factor of the stiffness; the
    /// model must be supported against rigid motion.
    pub fn natural_modes(&self, supports: &Supports, count: usize) -> ShellResult<Vec<ShellMode>> {
        let pres = self.prescribed(supports)?;
        let asm = self.assemble(&pres)?;
        let n = asm.pattern.n();
        let p = count.min(n);
        if p == 0 {
            return Ok(Vec::new());
        }
        let q = n.min((2 * p).max(p + 8));
        let fac = asm.pattern.factorise(&asm.k, "shell stiffness")?;
        let mdiag: Vec<f64> = (0..n)
            .map(|j| asm.m[asm.pattern.diagonal_position(j)])
            .collect();
        // Starting vectors: the mass diagonal, then deterministic pseudo-random vectors.
        let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut rand = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut x: Vec<Vec<f64>> = (0..q)
            .map(|c| {
                if c == 0 {
                    mdiag.clone()
                } else {
                    mdiag.iter().map(|&d| d * rand()).collect()
                }
            })
            .collect();
        let mut last = vec![f64::INFINITY; p];
        let mut y = vec![vec![0.0; n]; q];
        let mut mx = vec![0.0; n];
        for _iteration in 0..500 {
            for c in 0..q {
                asm.pattern.mul(&asm.m, &x[c], &mut y[c]);
            }
            let xb: Vec<Vec<f64>> = y
                .iter()
                .map(|yc| {
                    let mut v = yc.clone();
                    fac.solve_in_place(&mut v);
                    v
                })
                .collect();
            let mut kr = DMatrix::zeros(q, q);
            let mut mr = DMatrix::zeros(q, q);
            for i in 0..q {
                asm.pattern.mul(&asm.m, &xb[i], &mut mx);
                for j in 0..q {
                    kr[(i, j)] = dot(&xb[j], &y[i]);
                    mr[(i, j)] = dot(&xb[j], &mx);
                }
            }
            let kr = (&kr + kr.transpose()) * 0.5;
            let mr = (&mr + mr.transpose()) * 0.5;
            let chol = nalgebra::Cholesky::new(mr).ok_or_else(|| {
                ShellError::Eigen(
                    "the projected mass is not positive definite (a massless part?)".into(),
                )
            })?;
            let l = chol.l();
            let yk = l
                .solve_lower_triangular(&kr)
                .ok_or_else(|| ShellError::Eigen("singular projected mass".into()))?;
            let a = l
                .solve_lower_triangular(&yk.transpose())
                .ok_or_else(|| ShellError::Eigen("singular projected mass".into()))?;
            let a = (&a + a.transpose()) * 0.5;
            let eig = nalgebra::SymmetricEigen::new(a);
            let mut idx: Vec<usize> = (0..q).collect();
            idx.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
            let z = DMatrix::from_fn(q, q, |r, c| eig.eigenvectors[(r, idx[c])]);
            let qm = l
                .transpose()
                .solve_upper_triangular(&z)
                .ok_or_else(|| ShellError::Eigen("singular projected mass".into()))?;
            for c in 0..q {
                let col = &mut x[c];
                col.iter_mut().for_each(|v| *v = 0.0);
                for (i, xbi) in xb.iter().enumerate() {
                    let w = qm[(i, c)];
                    for (v, b) in col.iter_mut().zip(xbi) {
                        *v += w * b;
                    }
                }
            }
            let lam: Vec<f64> = idx.iter().take(p).map(|&i| eig.eigenvalues[i]).collect();
            let converged = lam
                .iter()
                .zip(&last)
                .all(|(l, o)| ((l - o) / l).abs() < 1e-12);
            last = lam;
            if converged {
                let nn = self.mesh.nodes.len();
                return Ok((0..p)
                    .map(|c| {
                        let omega = last[c].max(0.0).sqrt();
                        let mut shape = vec![[0.0; 6]; nn];
                        for (g, fr) in asm.free.iter().enumerate() {
                            if let Some(i) = fr {
                                shape[g / DOFS_PER_NODE][g % DOFS_PER_NODE] = x[c][*i];
                            }
                        }
                        ShellMode {
                            omega_rad_s: omega,
                            frequency_hz: omega / (2.0 * std::f64::consts::PI),
                            shape,
                        }
                    })
                    .collect());
            }
        }
        Err(ShellError::Eigen(format!(
            "subspace iteration did not converge in 500 iterations ({p} modes, {q} vectors)"
        )))
    }
}
