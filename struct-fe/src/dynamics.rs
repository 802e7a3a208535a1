//! Implicit time integration of `M a + C' v + K u = f(t)`: Newmark (average acceleration),
//! HHT-alpha and generalised-alpha (Chung & Hulbert 1993) as one one-step family, with the
//! time step chosen by the caller at every step.
//!
//! The balance is enforced at `t_{n+1-alpha_f}` for the internal and external forces and at
//! `t_{n+1-alpha_m}` for inertia, with Newmark's updates
//! `u1 = u0 + dt v0 + dt^2 ((1/2 - beta) a0 + beta a1)`, `v1 = v0 + dt ((1 - gamma) a0 + gamma a1)`.
//! The unknown is the correction to the predictor, solved with the effective matrix
//! `(1 - alpha_m)/(beta dt^2) M + (1 - alpha_f) gamma/(beta dt) C + (1 - alpha_f) K`, which is
//! refactorised (numerically only; the symbolic analysis is shared) only when dt changes.
//!
//! **The liquid's added mass.** A coupled step may carry the fluid's added-mass operator `S`
//! (`docs/PROTOCOL.md`, "The added-mass operator"): the wetted pressures at the end of the step
//! are `loads - S a1`, so the end-of-step force is `f1 = L loads - M_a a1` with
//! `M_a = L S P` ([`crate::model::AddedMass`]). It is a part of the *force* at `t_{n+1}`, so it
//! enters the balance at `n+1-alpha_f` with the force weight: `(1 - alpha_f) M_a a1`, and the
//! start-of-step force `f0` is the true force of the previous end (`L loads0 - M_a0 a0`, kept
//! in the state). With `a1 = delta / (beta dt^2)` the effective matrix gains
//! `(1 - alpha_f) / (beta dt^2) M_a` and the right-hand side nothing. The step is then exactly
//! the step without operator under the pressures `loads - S a1` (the fixed point a
//! partitioned coupling iteration converges to), for every member of the family: for
//! average acceleration this is the mass `M + M_a`; for HHT / generalised-alpha the liquid's
//! inertia is weighted like the forces (`alpha_f`), not like the structure's (`alpha_m`),
//! because the protocol defines it as a load at the end of the step.
//!
//! `M_a` is dense on the wetted equations and not symmetric, the effective matrix `A` is
//! sparse SPD: the step solves `(A + c_a E W E')` with `E` the wetted equations' unit columns
//! and `W` the dense block, by Woodbury's identity
//! `x = A^-1 b - Y (I + c_a W E' Y)^-1 c_a W E' A^-1 b`, `Y = A^-1 E`: exact (to round-off,
//! a dense LU of the small capacitance matrix), no change of the sparsity pattern, no
//! symmetry needed. `Y` (one sparse solve per wetted equation) is kept with the factorisation
//! of `A` (it changes with dt only); the capacitance LU is redone when dt or the operator
//! changes (the operator is compared value by value, so an operator resent with every
//! iteration of a window is factorised once). One step of iterative refinement with the
//! complete matrix follows, as without operator.

use crate::error::{Result, StructError};
use crate::model::{AddedMass, Model, WettedMeridian};
use crate::sparse::{dot, Factorisation};
use crate::CoupledStructure;

/// The integrator family member.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TimeScheme {
    /// Newmark beta = 1/4, gamma = 1/2: no numerical dissipation, energy conserving.
    AverageAcceleration,
    /// HHT-alpha, `alpha` in [-1/3, 0] (0 is average acceleration).
    Hht {
        /// The HHT parameter.
        alpha: f64,
    },
    /// Generalised-alpha with the spectral radius at infinite frequency `rho_inf` in [0, 1].
    GeneralizedAlpha {
        /// Spectral radius at infinite frequency.
        rho_inf: f64,
    },
}

/// Parameters of the family: balance at `n+1-alpha_f` (forces) and `n+1-alpha_m` (inertia).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SchemeParameters {
    /// Weight of t_n in the inertia balance.
    pub alpha_m: f64,
    /// Weight of t_n in the force balance.
    pub alpha_f: f64,
    /// Newmark beta.
    pub beta: f64,
    /// Newmark gamma.
    pub gamma: f64,
}

impl TimeScheme {
    /// The parameters (formulas of docs/REFERENCES.md s. 8).
    pub fn parameters(&self) -> Result<SchemeParameters> {
        match *self {
            TimeScheme::AverageAcceleration => Ok(SchemeParameters {
                alpha_m: 0.0,
                alpha_f: 0.0,
                beta: 0.25,
                gamma: 0.5,
            }),
            TimeScheme::Hht { alpha } => {
                if !(-1.0 / 3.0..=0.0).contains(&alpha) {
                    return Err(StructError::InvalidScheme(format!(
                        "HHT alpha = {alpha} must lie in [-1/3, 0]"
                    )));
                }
                Ok(SchemeParameters {
                    alpha_m: 0.0,
                    alpha_f: -alpha,
                    beta: (1.0 - alpha).powi(2) / 4.0,
                    gamma: (1.0 - 2.0 * alpha) / 2.0,
                })
            }
            TimeScheme::GeneralizedAlpha { rho_inf } => {
                if !(0.0..=1.0).contains(&rho_inf) {
                    return Err(StructError::InvalidScheme(format!(
                        "generalised-alpha spectral radius rho_inf = {rho_inf} must lie in [0, 1]"
                    )));
                }
                let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
                let alpha_f = rho_inf / (rho_inf + 1.0);
                Ok(SchemeParameters {
                    alpha_m,
                    alpha_f,
                    gamma: 0.5 - alpha_m + alpha_f,
                    beta: (1.0 - alpha_m + alpha_f).powi(2) / 4.0,
                })
            }
        }
    }
}

/// Displacement, velocity, acceleration (equation space).
#[derive(Clone, Debug, PartialEq)]
pub struct EquationKinematics {
    /// Displacements, m.
    pub u: Vec<f64>,
    /// Velocities, m/s.
    pub v: Vec<f64>,
    /// Accelerations, m/s^2.
    pub a: Vec<f64>,
}

/// A linear second-order system as the stepping algorithm sees it.
pub trait SecondOrderSystem {
    /// Number of equations.
    fn size(&self) -> usize;
    /// y = M x (kg).
    fn mul_mass(&self, x: &[f64], y: &mut [f64]);
    /// y = C x (kg/s).
    fn mul_damping(&self, x: &[f64], y: &mut [f64]);
    /// y = K x (N/m).
    fn mul_stiffness(&self, x: &[f64], y: &mut [f64]);
    /// Solves `(c_m M + c_c C + c_k K) x = rhs` in place; `dt` identifies the coefficients.
    fn solve_effective(&mut self, dt: f64, c: [f64; 3], rhs: &mut [f64]) -> Result<()>;
    /// Solves `(c_m M + c_c C + c_k K + c_a M_a) x = rhs` in place, `M_a` the liquid's added
    /// mass of the current step if the system has one (the default: it has none, `c_a` is
    /// ignored).
    fn solve_effective_with_added_mass(
        &mut self,
        dt: f64,
        c: [f64; 4],
        rhs: &mut [f64],
    ) -> Result<()> {
        self.solve_effective(dt, [c[0], c[1], c[2]], rhs)
    }
}

/// One step of the family: state at t_n, loads at t_n and t_{n+1}.
pub fn step<S: SecondOrderSystem>(
    sys: &mut S,
    p: &SchemeParameters,
    dt: f64,
    s0: &EquationKinematics,
    f0: &[f64],
    f1: &[f64],
) -> Result<EquationKinematics> {
    let n = sys.size();
    let SchemeParameters {
        alpha_m: am,
        alpha_f: af,
        beta,
        gamma,
    } = *p;
    let mut u_pred = vec![0.0; n];
    let mut v_pred = vec![0.0; n];
    for i in 0..n {
        u_pred[i] = s0.u[i] + dt * s0.v[i] + dt * dt * (0.5 - beta) * s0.a[i];
        v_pred[i] = s0.v[i] + dt * (1.0 - gamma) * s0.a[i];
    }
    let mut tmp = vec![0.0; n];
    let mut rhs: Vec<f64> = (0..n).map(|i| (1.0 - af) * f1[i] + af * f0[i]).collect();
    // inertia at n+1-alpha_m: only the alpha_m a_n part is known
    if am != 0.0 {
        sys.mul_mass(&s0.a, &mut tmp);
        rhs.iter_mut().zip(&tmp).for_each(|(r, t)| *r -= am * t);
    }
    let vx: Vec<f64> = (0..n)
        .map(|i| (1.0 - af) * v_pred[i] + af * s0.v[i])
        .collect();
    sys.mul_damping(&vx, &mut tmp);
    rhs.iter_mut().zip(&tmp).for_each(|(r, t)| *r -= t);
    let ux: Vec<f64> = (0..n)
        .map(|i| (1.0 - af) * u_pred[i] + af * s0.u[i])
        .collect();
    sys.mul_stiffness(&ux, &mut tmp);
    rhs.iter_mut().zip(&tmp).for_each(|(r, t)| *r -= t);
    // c_a: the added mass is part of the force at t_{n+1} (weight 1 - alpha_f), a1 = delta /
    // (beta dt^2); see the module documentation.
    let c = [
        (1.0 - am) / (beta * dt * dt),
        (1.0 - af) * gamma / (beta * dt),
        1.0 - af,
        (1.0 - af) / (beta * dt * dt),
    ];
    sys.solve_effective_with_added_mass(dt, c, &mut rhs)?;
    let delta = rhs;
    let mut s1 = EquationKinematics {
        u: u_pred,
        v: v_pred,
        a: vec![0.0; n],
    };
    for i in 0..n {
        s1.u[i] += delta[i];
        s1.a[i] = delta[i] / (beta * dt * dt);
        s1.v[i] += gamma * dt * s1.a[i];
    }
    Ok(s1)
}

/// Cached effective factorisation with the Woodbury data of the damping correction.
struct EffectiveFactor {
    dt: f64,
    factor: Factorisation,
    /// A^{-1} U for the low-rank damping correction columns.
    y: Vec<Vec<f64>>,
    /// LU of I + c_c S U' A^{-1} U.
    small: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    c_c: f64,
    /// `B^-1 e_q` for every wetted equation `q` (`B` the effective matrix with the damping
    /// correction), computed when an added mass first meets this dt.
    wet: Option<Vec<Vec<f64>>>,
}

/// The dense update `c E W E'` of an SPD base `B` by Woodbury: the LU of the capacitance
/// matrix `I + c W E' B^-1 E` and `c W`, for the columns `Y = B^-1 E` kept elsewhere.
struct DenseCorrection {
    equations: Vec<usize>,
    cw: nalgebra::DMatrix<f64>,
    lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

impl DenseCorrection {
    fn new(added: &AddedMass, c: f64, y: &[Vec<f64>]) -> Self {
        let m = added.equations.len();
        let cw = &added.block * c;
        let g = nalgebra::DMatrix::from_fn(m, m, |i, j| y[j][added.equations[i]]);
        let cap = nalgebra::DMatrix::identity(m, m) + &cw * g;
        DenseCorrection {
            equations: added.equations.clone(),
            cw,
            lu: cap.lu(),
        }
    }

    /// x = B^-1 b (given) becomes (B + c E W E')^-1 b.
    fn apply(&self, y: &[Vec<f64>], x: &mut [f64]) -> Result<()> {
        let xq = nalgebra::DVector::from_iterator(
            self.equations.len(),
            self.equations.iter().map(|&q| x[q]),
        );
        let t = self
            .lu
            .solve(&(&self.cw * xq))
            .ok_or(StructError::Factorisation {
                matrix: "added-mass correction (Woodbury)",
                detail: "singular capacitance matrix".into(),
            })?;
        for (yk, tk) in y.iter().zip(t.iter()) {
            for (xi, yi) in x.iter_mut().zip(yk) {
                *xi -= tk * yi;
            }
        }
        Ok(())
    }
}

/// The added mass of the current step and the operator it was formed from.
struct AddedMassTerm {
    operator: Vec<f64>,
    mass: AddedMass,
    /// Changes whenever the operator does (keys the capacitance cache).
    version: u64,
}

/// The capacitance factorisation for one (dt, c_a, operator).
struct CorrectionCache {
    dt: f64,
    c_a: f64,
    version: u64,
    correction: DenseCorrection,
}

/// The assembled model seen as a second-order system, with the factorisation cache.
pub(crate) struct SparseSystem {
    pub model: Model,
    cache: Option<EffectiveFactor>,
    /// Number of numeric factorisations of the effective matrix so far.
    pub refactorisations: usize,
    /// The liquid's added mass of the current step, if any (see the module documentation).
    added: Option<AddedMassTerm>,
    added_active: bool,
    correction: Option<CorrectionCache>,
    /// Number of added-mass matrices formed from an operator (a new operator).
    pub added_mass_updates: usize,
    /// Number of capacitance factorisations of the added-mass correction (a new operator or
    /// a new dt).
    pub added_mass_factorisations: usize,
}

impl SparseSystem {
    pub fn new(model: Model) -> Self {
        SparseSystem {
            model,
            cache: None,
            refactorisations: 0,
            added: None,
            added_active: false,
            correction: None,
            added_mass_updates: 0,
            added_mass_factorisations: 0,
        }
    }

    /// Sets the liquid's added-mass operator of the next solves (`None`: none). The added
    /// mass is formed again only when the operator differs from the last one.
    pub fn set_added_mass(&mut self, operator: Option<&[f64]>) -> Result<()> {
        let Some(s) = operator else {
            self.added_active = false;
            return Ok(());
        };
        if self.added.as_ref().is_none_or(|t| t.operator != s) {
            let mass = self.model.added_mass(s)?;
            let version = self.added.as_ref().map_or(0, |t| t.version + 1);
            self.added = Some(AddedMassTerm {
                operator: s.to_vec(),
                mass,
                version,
            });
            self.added_mass_updates += 1;
        }
        self.added_active = true;
        Ok(())
    }

    /// The added mass in use, if any.
    pub fn added_mass(&self) -> Option<&AddedMass> {
        self.added
            .as_ref()
            .filter(|_| self.added_active)
            .map(|t| &t.mass)
    }

    /// Solves `(c_m M + c_c C' + c_k K + c_a M_a) x = rhs`, `M_a` only if one is set.
    fn solve_full(&mut self, dt: f64, c: [f64; 3], c_a: f64, rhs: &mut [f64]) -> Result<()> {
        if self.cache.as_ref().is_none_or(|f| f.dt != dt) {
            let m = &self.model;
            let vals: Vec<f64> = (0..m.mass.len())
                .map(|i| c[0] * m.mass[i] + c[1] * m.damping[i] + c[2] * m.stiffness[i])
                .collect();
            let factor = m.pattern.factorise(&vals, "effective matrix")?;
            let cols = &m.damping_correction.columns;
            let y: Vec<Vec<f64>> = cols
                .iter()
                .map(|u| {
                    let mut x = u.clone();
                    factor.solve_in_place(&mut x);
                    x
                })
                .collect();
            let small = if cols.is_empty() {
                None
            } else {
                let k = cols.len();
                let uty = nalgebra::DMatrix::from_fn(k, k, |i, j| dot(&cols[i], &y[j]));
                let q = nalgebra::DMatrix::identity(k, k) + &m.damping_correction.s * uty * c[1];
                Some(q.lu())
            };
            self.cache = Some(EffectiveFactor {
                dt,
                factor,
                y,
                small,
                c_c: c[1],
                wet: None,
            });
            self.correction = None;
            self.refactorisations += 1;
        }
        let with_added = self.added_active && c_a != 0.0 && self.added.is_some();
        if with_added {
            self.prepare_added_mass(dt, c_a)?;
        }
        let b = rhs.to_vec();
        self.apply_inverse(rhs, with_added)?;
        // one step of iterative refinement: the energy identities of the scheme hold to
        // round-off only if the step equations are solved to round-off.
        let m = &self.model;
        let n = b.len();
        let mut r = b;
        let mut t = vec![0.0; n];
        m.pattern.mul(&m.mass, rhs, &mut t);
        r.iter_mut().zip(&t).for_each(|(ri, ti)| *ri -= c[0] * ti);
        m.damping_mul(rhs, &mut t);
        r.iter_mut().zip(&t).for_each(|(ri, ti)| *ri -= c[1] * ti);
        m.pattern.mul(&m.stiffness, rhs, &mut t);
        r.iter_mut().zip(&t).for_each(|(ri, ti)| *ri -= c[2] * ti);
        if with_added {
            if let Some(a) = &self.added {
                a.mass.mul_add(-c_a, rhs, &mut r);
            }
        }
        self.apply_inverse(&mut r, with_added)?;
        rhs.iter_mut().zip(&r).for_each(|(x, d)| *x += d);
        Ok(())
    }

    /// The columns `B^-1 E` for this dt and the capacitance LU for this (dt, c_a, operator).
    fn prepare_added_mass(&mut self, dt: f64, c_a: f64) -> Result<()> {
        let Some(term) = &self.added else {
            return Ok(());
        };
        if self.cache.as_ref().is_some_and(|f| f.wet.is_none()) {
            let n = self.model.equations();
            let mut cols = Vec::with_capacity(term.mass.equations.len());
            for &q in &term.mass.equations {
                let mut x = vec![0.0; n];
                x[q] = 1.0;
                self.apply_effective_inverse(&mut x)?;
                cols.push(x);
            }
            if let Some(f) = self.cache.as_mut() {
                f.wet = Some(cols);
            }
        }
        let fresh = self
            .correction
            .as_ref()
            .is_some_and(|k| k.dt == dt && k.c_a == c_a && k.version == term.version);
        if !fresh {
            let y = self
                .cache
                .as_ref()
                .and_then(|f| f.wet.as_deref())
                .expect("columns computed above");
            self.correction = Some(CorrectionCache {
                dt,
                c_a,
                version: term.version,
                correction: DenseCorrection::new(&term.mass, c_a, y),
            });
            self.added_mass_factorisations += 1;
        }
        Ok(())
    }

    /// x = B^-1 x, or (B + c_a M_a)^-1 x with the prepared added-mass correction.
    fn apply_inverse(&self, x: &mut [f64], with_added: bool) -> Result<()> {
        self.apply_effective_inverse(x)?;
        if with_added {
            let f = self.cache.as_ref().expect("factorised before use");
            let y = f.wet.as_deref().expect("prepared before use");
            let k = self.correction.as_ref().expect("prepared before use");
            k.correction.apply(y, x)?;
        }
        Ok(())
    }
}

impl SecondOrderSystem for SparseSystem {
    fn size(&self) -> usize {
        self.model.equations()
    }
    fn mul_mass(&self, x: &[f64], y: &mut [f64]) {
        self.model.pattern.mul(&self.model.mass, x, y)
    }
    fn mul_damping(&self, x: &[f64], y: &mut [f64]) {
        self.model.damping_mul(x, y)
    }
    fn mul_stiffness(&self, x: &[f64], y: &mut [f64]) {
        self.model.pattern.mul(&self.model.stiffness, x, y)
    }
    /// Without the added mass, even if one is set.
    fn solve_effective(&mut self, dt: f64, c: [f64; 3], rhs: &mut [f64]) -> Result<()> {
        self.solve_full(dt, c, 0.0, rhs)
    }
    fn solve_effective_with_added_mass(
        &mut self,
        dt: f64,
        c: [f64; 4],
        rhs: &mut [f64],
    ) -> Result<()> {
        self.solve_full(dt, [c[0], c[1], c[2]], c[3], rhs)
    }
}

impl SparseSystem {
    /// x = (A + c_c U S U')^{-1} x with the cached factorisation of A (Woodbury).
    fn apply_effective_inverse(&self, rhs: &mut [f64]) -> Result<()> {
        let f = self.cache.as_ref().expect("factorised before use");
        f.factor.solve_in_place(rhs);
        if let Some(lu) = &f.small {
            let cols = &self.model.damping_correction.columns;
            let z = nalgebra::DVector::from_iterator(cols.len(), cols.iter().map(|u| dot(u, rhs)));
            let sz = &self.model.damping_correction.s * z * f.c_c;
            let t = lu.solve(&sz).ok_or(StructError::Factorisation {
                matrix: "damping correction (Woodbury)",
                detail: "singular capacitance matrix".into(),
            })?;
            for (yk, tk) in f.y.iter().zip(t.iter()) {
                for (r, yi) in rhs.iter_mut().zip(yk) {
                    *r -= tk * yi;
                }
            }
        }
        Ok(())
    }
}

/// Energy bookkeeping (J). `residual_j` is zero for average acceleration (exact discrete
/// balance) and measures the numerical dissipation of the dissipative schemes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyBalance {
    /// Kinetic energy now.
    pub kinetic_j: f64,
    /// Strain energy now.
    pub strain_j: f64,
    /// Work of the external forces since the start (trapezoidal in force, exact for linear
    /// load variation within a step).
    pub external_work_j: f64,
    /// Energy dissipated by Rayleigh damping since the start.
    pub damping_dissipation_j: f64,
    /// Kinetic + strain energy at the start.
    pub initial_j: f64,
}

impl EnergyBalance {
    /// kinetic + strain - initial - external work + damping dissipation.
    pub fn residual_j(&self) -> f64 {
        self.kinetic_j + self.strain_j - self.initial_j - self.external_work_j
            + self.damping_dissipation_j
    }
}

/// How the transient run starts.
#[derive(Clone, Debug, PartialEq)]
pub enum InitialState {
    /// u = 0, v = 0, a from the initial load (consistent initial acceleration).
    Rest,
    /// Static equilibrium under the initial load (constant pressures plus the initial wetted
    /// pressures): u = K^-1 f0, v = 0, a consistent (zero up to round-off).
    StaticEquilibrium,
    /// Given nodal displacements and velocities (r, z); a consistent.
    Given {
        /// Displacement (r, z) of every mesh node, m.
        displacement_m: Vec<[f64; 2]>,
        /// Velocity (r, z) of every mesh node, m/s.
        velocity_m_s: Vec<[f64; 2]>,
    },
}

/// Motion of the wetted nodes at the end of a step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepState {
    /// Time at the end of the step, s.
    pub time_s: f64,
    /// Displacement (r, z) of each wetted node, m.
    pub displacement_m: Vec<[f64; 2]>,
    /// Velocity (r, z) of each wetted node, m/s.
    pub velocity_m_s: Vec<[f64; 2]>,
    /// Acceleration (r, z) of each wetted node, m/s^2.
    pub acceleration_m_s2: Vec<[f64; 2]>,
}

#[derive(Clone, Debug)]
struct State {
    time_s: f64,
    kin: EquationKinematics,
    force: Vec<f64>,
    energy: EnergyBalance,
    steps: usize,
}

/// Transient solver over an assembled model; implements [`CoupledStructure`].
pub struct TransientSolver {
    sys: SparseSystem,
    params: SchemeParameters,
    initial: InitialState,
    state: State,
    saved: Option<State>,
}

impl TransientSolver {
    /// Sets up the run at t = 0 under the initial wetted pressures (Pa, one per wetted node;
    /// empty when the model has no wetted surface).
    pub fn new(
        model: Model,
        scheme: TimeScheme,
        initial_pressures_pa: &[f64],
        initial: InitialState,
    ) -> Result<Self> {
        let params = scheme.parameters()?;
        let mut sys = SparseSystem::new(model);
        let state = initial_state(&mut sys, &initial, 0.0, initial_pressures_pa, None)?;
        Ok(TransientSolver {
            sys,
            params,
            initial,
            state,
            saved: None,
        })
    }

    /// Replaces the initial load before the first step: the run restarts at `time_s` as if
    /// built with `initial_pressures_pa` (the initial state is rebuilt from the
    /// [`InitialState`] given at construction: a static equilibrium is solved again under the
    /// new load; the consistent initial acceleration is recomputed in every case). This is how
    /// a coupling server applies the fluid's initial pressures. Fails after the first step.
    pub fn set_initial_loads(&mut self, time_s: f64, initial_pressures_pa: &[f64]) -> Result<()> {
        self.set_initial_loads_with_added_mass(time_s, initial_pressures_pa, None)
    }

    /// [`TransientSolver::set_initial_loads`] with the liquid's added-mass operator (see
    /// [`Model::added_mass`]): the initial acceleration solves
    /// `(M + M_a) a0 = f(t0) - C' v0 - K u0` and the initial force is the true one,
    /// `f(t0) - M_a a0` (the pressures `loads - S a0`).
    pub fn set_initial_loads_with_added_mass(
        &mut self,
        time_s: f64,
        initial_pressures_pa: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<()> {
        if self.state.steps > 0 {
            return Err(StructError::InitialLoadsAfterStart {
                steps: self.state.steps,
            });
        }
        self.state = initial_state(
            &mut self.sys,
            &self.initial,
            time_s,
            initial_pressures_pa,
            added_mass,
        )?;
        self.saved = None;
        Ok(())
    }

    /// The assembled model.
    pub fn model(&self) -> &Model {
        &self.sys.model
    }
    /// Gives the model back (to solve for its modes with an added mass, say).
    pub fn into_model(self) -> Model {
        self.sys.model
    }
    /// Time of the current state, s.
    pub fn time_s(&self) -> f64 {
        self.state.time_s
    }
    /// Steps taken since the start.
    pub fn steps(&self) -> usize {
        self.state.steps
    }
    /// The energy bookkeeping now.
    pub fn energy(&self) -> EnergyBalance {
        self.state.energy
    }
    /// Numeric factorisations of the effective matrix so far (one per distinct dt sequence).
    pub fn refactorisations(&self) -> usize {
        self.sys.refactorisations
    }
    /// Added-mass matrices formed so far (one per distinct operator received).
    pub fn added_mass_updates(&self) -> usize {
        self.sys.added_mass_updates
    }
    /// Capacitance factorisations of the added-mass correction so far (one per new operator
    /// or new dt while an operator is in use).
    pub fn added_mass_factorisations(&self) -> usize {
        self.sys.added_mass_factorisations
    }
    /// Displacements, velocities and accelerations now (equation space).
    pub fn kinematics(&self) -> &EquationKinematics {
        &self.state.kin
    }
    /// Displacement (r, z) of every mesh node now, m (0 on fixed DOFs).
    pub fn nodal_displacements_m(&self) -> Vec<[f64; 2]> {
        self.sys.model.expand(&self.state.kin.u)
    }
    /// Velocity (r, z) of every mesh node now, m/s.
    pub fn nodal_velocities_m_s(&self) -> Vec<[f64; 2]> {
        self.sys.model.expand(&self.state.kin.v)
    }
    /// Element-centre stresses (Pa).
    pub fn element_stresses_pa(&self) -> Vec<[f64; 4]> {
        self.sys
            .model
            .element_stresses(&self.nodal_displacements_m())
    }
    /// Displacements (r, z) of chosen structure nodes now (one history row).
    pub fn probe_displacements_m(&self, nodes: &[usize]) -> Vec<[f64; 2]> {
        self.sys.model.probe(&self.state.kin.u, nodes)
    }

    /// Advances by `dt` with the load `f1` (equation space) at the end of the step.
    pub fn advance_with_load(&mut self, dt: f64, f1: Vec<f64>) -> Result<()> {
        self.advance_with_load_and_added_mass(dt, f1, None)
    }

    /// Advances by `dt` with the wetted pressures `loads - S a1` at the end of the step, `S`
    /// the liquid's added-mass operator (`n` by `2 n`, row-major, Pa per m/s^2; see
    /// [`Model::added_mass`]) and `a1` the end-of-step accelerations of the wetted nodes,
    /// taken implicitly (module documentation). Without an operator, [`CoupledStructure::advance`].
    pub fn advance_with_added_mass(
        &mut self,
        dt: f64,
        nodal_pressures_pa: &[f64],
        added_mass: Option<&[f64]>,
    ) -> Result<StepState> {
        let f1 = self.sys.model.load(nodal_pressures_pa)?;
        self.advance_with_load_and_added_mass(dt, f1, added_mass)?;
        Ok(self.wetted_state())
    }

    /// [`TransientSolver::advance_with_load`] with the liquid's added-mass operator: the
    /// end-of-step force is `f1 - M_a a1` (kept as the next step's start force).
    pub fn advance_with_load_and_added_mass(
        &mut self,
        dt: f64,
        mut f1: Vec<f64>,
        added_mass: Option<&[f64]>,
    ) -> Result<()> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(StructError::InvalidTimeStep(dt));
        }
        self.sys.set_added_mass(added_mass)?;
        let s0 = &self.state;
        let k1 = step(&mut self.sys, &self.params, dt, &s0.kin, &s0.force, &f1);
        if let (Ok(k1), Some(a)) = (&k1, self.sys.added_mass()) {
            a.mul_add(-1.0, &k1.a, &mut f1);
        }
        self.sys.set_added_mass(None)?;
        let k1 = k1?;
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
    pub fn wetted_state(&self) -> StepState {
        let m = &self.sys.model;
        let nodes = &m.wetted.structure_nodes;
        StepState {
            time_s: self.state.time_s,
            displacement_m: m.probe(&self.state.kin.u, nodes),
            velocity_m_s: m.probe(&self.state.kin.v, nodes),
            acceleration_m_s2: m.probe(&self.state.kin.a, nodes),
        }
    }
}

/// The state at `time_s` for the initial description and the initial wetted pressures (with
/// the liquid's added-mass operator, if any: the acceleration is consistent with it and the
/// force is the true one, `f0 - M_a a0`).
fn initial_state(
    sys: &mut SparseSystem,
    initial: &InitialState,
    time_s: f64,
    initial_pressures_pa: &[f64],
    added_mass: Option<&[f64]>,
) -> Result<State> {
    let added = added_mass.map(|s| sys.model.added_mass(s)).transpose()?;
    let model = &sys.model;
    let mut f0 = model.load(initial_pressures_pa)?;
    let n = model.equations();
    let (u, v) = match initial {
        InitialState::Rest => (vec![0.0; n], vec![0.0; n]),
        InitialState::StaticEquilibrium => (model.static_solve(&f0)?, vec![0.0; n]),
        InitialState::Given {
            displacement_m,
            velocity_m_s,
        } => (model.restrict(displacement_m), model.restrict(velocity_m_s)),
    };
    let a = consistent_acceleration(sys, &u, &v, &f0, added.as_ref())?;
    if let Some(m) = &added {
        m.mul_add(-1.0, &a, &mut f0);
    }
    let kin = EquationKinematics { u, v, a };
    let mut energy = EnergyBalance::default();
    let (ke, se) = energies(sys, &kin);
    energy.kinetic_j = ke;
    energy.strain_j = se;
    energy.initial_j = ke + se;
    Ok(State {
        time_s,
        kin,
        force: f0,
        energy,
        steps: 0,
    })
}

fn energies(sys: &SparseSystem, k: &EquationKinematics) -> (f64, f64) {
    let m = &sys.model;
    (
        0.5 * m.pattern.quadratic_form(&m.mass, &k.v),
        0.5 * m.pattern.quadratic_form(&m.stiffness, &k.u),
    )
}

/// a0 = M^-1 (f0 - C' v0 - K u0), or `(M + M_a)^-1 (...)` with the liquid's added mass
/// (Woodbury on the mass factorisation, then one step of iterative refinement).
fn consistent_acceleration(
    sys: &mut SparseSystem,
    u: &[f64],
    v: &[f64],
    f0: &[f64],
    added: Option<&AddedMass>,
) -> Result<Vec<f64>> {
    let n = u.len();
    let mut r = f0.to_vec();
    let mut t = vec![0.0; n];
    sys.mul_stiffness(u, &mut t);
    r.iter_mut().zip(&t).for_each(|(a, b)| *a -= b);
    sys.mul_damping(v, &mut t);
    r.iter_mut().zip(&t).for_each(|(a, b)| *a -= b);
    let mf = sys.model.factorise_mass()?;
    let Some(added) = added else {
        mf.solve_in_place(&mut r);
        return Ok(r);
    };
    let y: Vec<Vec<f64>> = added
        .equations
        .iter()
        .map(|&q| {
            let mut x = vec![0.0; n];
            x[q] = 1.0;
            mf.solve_in_place(&mut x);
            x
        })
        .collect();
    let corr = DenseCorrection::new(added, 1.0, &y);
    let solve = |x: &mut [f64]| -> Result<()> {
        mf.solve_in_place(x);
        corr.apply(&y, x)
    };
    let mut a = r.clone();
    solve(&mut a)?;
    let mut res = r;
    sys.mul_mass(&a, &mut t);
    res.iter_mut().zip(&t).for_each(|(x, y)| *x -= y);
    added.mul_add(-1.0, &a, &mut res);
    solve(&mut res)?;
    a.iter_mut().zip(&res).for_each(|(x, d)| *x += d);
    Ok(a)
}

impl CoupledStructure for TransientSolver {
    fn wetted_meridian(&self) -> WettedMeridian {
        self.sys.model.wetted.clone()
    }
    fn advance(&mut self, dt: f64, nodal_pressures_pa: &[f64]) -> Result<StepState> {
        let f1 = self.sys.model.load(nodal_pressures_pa)?;
        self.advance_with_load(dt, f1)?;
        Ok(self.wetted_state())
    }
    fn checkpoint(&mut self) {
        self.saved = Some(self.state.clone());
    }
    fn restore(&mut self) -> Result<()> {
        self.state = self.saved.clone().ok_or(StructError::NoCheckpoint)?;
        Ok(())
    }
}
