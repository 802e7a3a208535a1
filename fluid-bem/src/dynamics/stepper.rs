//! The adaptive integrator of the bubble, written once for every [`Discretisation`]:
//! Dormand-Prince 5(4) attempts (nothing committed) and commits, the step controller and the
//! bounds on dt, the work the bodies do on the liquid, events, redistribution and the
//! diagnostics' energy balance.

use super::physics;
use super::{Diagnostics, Discretisation, Event, Pressures, SimError};
use crate::ode::{A, B4, B5, C};
use crate::scene::{BodyMotion, Scene, SurfaceKinematics};
use std::f64::consts::PI;

/// The state the integrator carries, with everything solved at it.
pub struct Snapshot<S: Discretisation> {
    /// Time, R_max sqrt(rho / P_o).
    pub t: f64,
    /// The boundary-value problem solved at this state.
    pub solution: S::Solution,
    /// Velocity of the bubble nodes, laid out as the state's positions (blocks of `n`).
    pub velocity: Vec<f64>,
    /// D phi / D t on the bubble nodes.
    pub dphidt: Vec<f64>,
    /// Bubble volume, R_max^3.
    pub volume: f64,
    /// Bubble surface area, R_max^2.
    pub area: f64,
    /// Gas pressure in the bubble, P_o.
    pub gas_pressure: f64,
    /// Kinematics of each body at t.
    pub bodies: Vec<SurfaceKinematics>,
}

/// A Dormand-Prince attempt that has not been committed.
pub struct Attempt<S: Discretisation> {
    /// The step tried, R_max sqrt(rho / P_o).
    pub dt: f64,
    y: Vec<f64>,
    k_end: Vec<f64>,
    /// The state at the end of the step, solved.
    pub snap: Snapshot<S>,
    /// Local error over the tolerance (accepted when <= 1).
    pub error: f64,
}

/// A running simulation of the scene's bubble on the discretisation `S` (by default the
/// axisymmetric boundary-element method).
pub struct Simulation<S: Discretisation = crate::axisym::Axisymmetric> {
    scene: Scene,
    surface: S,
    initial_volume: f64,
    /// Bubble state: positions (blocks of n), then the potential (n).
    y: Vec<f64>,
    k0: Vec<f64>,
    snap: Snapshot<S>,
    dt: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Steps tried and rejected.
    pub rejected_steps: usize,
    /// Redistributions of the bubble's nodes.
    pub redistributions: usize,
    body_work: f64,
    last_power: f64,
    last_dt: f64,
    initial_energy: f64,
    pressures: Option<Pressures>,
}

/// Solves the boundary-value problem at (t, y) and returns dy/dt with the solved state.
fn evaluate<S: Discretisation>(
    scene: &Scene,
    surface: &S,
    initial_volume: f64,
    t: f64,
    y: &[f64],
) -> Result<(Vec<f64>, Snapshot<S>), SimError> {
    let nb = surface.bubble_nodes();
    let bodies: Vec<SurfaceKinematics> = scene
        .bodies
        .iter()
        .map(|body| body.motion.kinematics(t, &body.geometry))
        .collect();
    for (i, v) in y.iter().enumerate() {
        if !v.is_finite() {
            return Err(SimError::NotFinite { t, node: i % nb });
        }
    }
    let solution = surface.solve(scene, t, y, &bodies)?;
    let volume = surface.volume(&solution);
    if volume.is_nan() || volume <= 0.0 {
        return Err(SimError::Volume { t });
    }
    let area = surface.area(&solution);
    let b = &scene.bubble;
    let gas_pressure = physics::gas_pressure(b, initial_volume, volume);
    let motion = surface.surface_motion(scene, &solution);
    let mut dphidt = vec![0.0; nb];
    for j in 0..nb {
        let u2 = physics::speed_squared(&motion.velocity, nb, j);
        dphidt[j] = physics::bernoulli_dphi_dt(
            b,
            scene.gravity,
            gas_pressure,
            motion.curvature[j],
            u2,
            motion.z[j],
        );
    }
    let mut dy = Vec::with_capacity(y.len());
    dy.extend_from_slice(&motion.velocity);
    dy.extend_from_slice(&dphidt);
    for (j, v) in dy.iter().enumerate() {
        if !v.is_finite() {
            return Err(SimError::NotFinite { t, node: j % nb });
        }
    }
    let snap = Snapshot {
        t,
        solution,
        velocity: motion.velocity,
        dphidt,
        volume,
        area,
        gas_pressure,
        bodies,
    };
    Ok((dy, snap))
}

impl<S: Discretisation> Simulation<S> {
    /// A simulation of `scene` on `surface`, solved at t = 0.
    pub fn with_discretisation(scene: Scene, surface: S) -> Result<Self, SimError> {
        let y = surface.initial_state(&scene);
        let initial_volume = physics::initial_volume(&scene.bubble);
        let dt = scene.numerics.dt_initial;
        let (k0, snap) = evaluate(&scene, &surface, initial_volume, 0.0, &y)?;
        let mut sim = Simulation {
            scene,
            surface,
            initial_volume,
            y,
            k0,
            snap,
            dt,
            steps: 0,
            rejected_steps: 0,
            redistributions: 0,
            body_work: 0.0,
            last_power: 0.0,
            last_dt: 0.0,
            initial_energy: 0.0,
            pressures: None,
        };
        sim.refresh_pressures()?;
        sim.last_power = sim
            .pressures
            .as_ref()
            .map(|p| p.powers.iter().sum())
            .unwrap_or(0.0);
        sim.initial_energy = sim.diagnostics().total_energy;
        Ok(sim)
    }

    fn evaluate(&self, t: f64, y: &[f64]) -> Result<(Vec<f64>, Snapshot<S>), SimError> {
        evaluate(&self.scene, &self.surface, self.initial_volume, t, y)
    }

    /// The scene being simulated.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The discretisation of the liquid's boundary.
    pub fn discretisation(&self) -> &S {
        &self.surface
    }

    /// Time of the last committed state, R_max sqrt(rho / P_o).
    pub fn time(&self) -> f64 {
        self.snap.t
    }

    /// The last committed state, solved.
    pub fn snapshot(&self) -> &Snapshot<S> {
        &self.snap
    }

    /// Number of bubble nodes.
    pub fn n_bubble(&self) -> usize {
        self.surface.bubble_nodes()
    }

    /// Total energy at t = 0 (for the drift).
    pub fn initial_energy(&self) -> f64 {
        self.initial_energy
    }

    /// Bubble volume at t = 0, R_max^3.
    pub fn initial_volume(&self) -> f64 {
        self.initial_volume
    }

    /// The state vector: the bubble nodes' positions (blocks of `n`), then their potential.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// What the bubble's surface shows (a fold or a pinch) at the last committed state, for
    /// the error of a run whose steps have collapsed.
    pub fn surface_diagnosis(&self) -> Option<String> {
        self.surface.surface_diagnosis(&self.y)
    }

    /// The error of a step that fell below its floor at `t` with the last attempt's `reason`,
    /// naming what the bubble's surface shows.
    fn step_underflow(&self, t: f64, dt: f64, reason: String) -> SimError {
        let surface = self
            .surface_diagnosis()
            .unwrap_or_else(|| "the bubble surface is unstable".into());
        SimError::StepUnderflow {
            t,
            dt,
            surface,
            reason,
        }
    }

    /// The step the integrator proposes next: its error-controlled estimate, bounded by the
    /// largest step, the change of potential per step and the end time.
    pub fn proposed_dt(&self) -> f64 {
        let num = &self.scene.numerics;
        let nb = self.surface.bubble_nodes();
        let dphi = &self.k0[self.k0.len() - nb..];
        let dphi_rate = dphi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let dt_phi = if dphi_rate > 0.0 {
            num.dphi_max / dphi_rate
        } else {
            num.dt_max
        };
        self.dt
            .min(num.dt_max)
            .min(dt_phi)
            .min((self.scene.end_time - self.snap.t).max(1e-14))
    }

    /// One Dormand-Prince 5(4) attempt of length `dt` from the current state, with the bodies'
    /// current motions. Nothing is committed.
    pub fn attempt(&self, dt: f64) -> Result<Attempt<S>, SimError> {
        let t = self.snap.t;
        let n = self.y.len();
        let mut k: Vec<Vec<f64>> = vec![self.k0.clone()];
        let mut end = None;
        for s in 1..7 {
            let mut ys = self.y.clone();
            for (j, kj) in k.iter().enumerate() {
                let a = A[s][j];
                if a != 0.0 {
                    for c in 0..n {
                        ys[c] += dt * a * kj[c];
                    }
                }
            }
            self.surface.constrain(&mut ys);
            let (ks, snap) = self.evaluate(t + C[s] * dt, &ys)?;
            k.push(ks);
            if s == 6 {
                end = Some((ys, snap));
            }
        }
        let mut error: f64 = 0.0;
        for c in 0..n {
            let mut e = 0.0;
            for (s, ks) in k.iter().enumerate() {
                e += (B5[s] - B4[s]) * ks[c];
            }
            let scale = self.scene.numerics.tolerance * (1.0 + self.y[c].abs());
            error = error.max((dt * e).abs() / scale);
        }
        let (y, snap) = end.expect("seven stages");
        Ok(Attempt {
            dt,
            y,
            k_end: k.pop().expect("stages"),
            snap,
            error,
        })
    }

    /// Step-size factor the error controller proposes after an attempt with this error.
    pub fn step_factor(error: f64) -> f64 {
        step_factor(error)
    }

    /// Makes an attempt the new state and finishes the step (pressures, body work, events,
    /// redistribution). Returns the event that ends the run, if one happened.
    pub fn commit(&mut self, attempt: Attempt<S>) -> Result<Option<Event>, SimError> {
        self.commit_with_pressures(attempt, None)
    }

    /// [`Simulation::commit`] with the pressures at the attempt's end already solved for
    /// (the coupling has them from its last exchange), so they are not solved again.
    pub fn commit_with_pressures(
        &mut self,
        attempt: Attempt<S>,
        pressures: Option<Pressures>,
    ) -> Result<Option<Event>, SimError> {
        let Attempt {
            dt,
            y,
            k_end,
            snap,
            error,
        } = attempt;
        self.y = y;
        self.k0 = k_end;
        self.snap = snap;
        self.steps += 1;
        self.dt = dt * step_factor(error);
        self.last_dt = dt;
        let power_before = self.last_power;
        match pressures {
            Some(p) => self.pressures = Some(p),
            None => self.refresh_pressures()?,
        }
        let power = self
            .pressures
            .as_ref()
            .map(|p| p.powers.iter().sum())
            .unwrap_or(0.0);
        self.body_work += 0.5 * (power_before + power) * self.last_dt;
        self.last_power = power;
        if let Some(ev) = self.surface.detect_event(&self.scene, &self.snap, &self.y) {
            return Ok(Some(ev));
        }
        self.maybe_redistribute()?;
        Ok(None)
    }

    /// Fails if the step budget is spent.
    pub fn check_step_budget(&self) -> Result<(), SimError> {
        if self.steps >= self.scene.numerics.max_steps {
            return Err(SimError::MaxSteps {
                steps: self.steps,
                t: self.snap.t,
            });
        }
        Ok(())
    }

    /// Advances one accepted step. Returns the event that ends the run, if one happened.
    pub fn step(&mut self) -> Result<Option<Event>, SimError> {
        self.check_step_budget()?;
        let t = self.snap.t;
        let mut dt = self.proposed_dt();
        loop {
            match self.attempt(dt) {
                Ok(a) if a.error <= 1.0 => return self.commit(a),
                Ok(a) => {
                    self.rejected_steps += 1;
                    dt *= step_factor(a.error);
                    if dt < 1e-12 {
                        let reason = format!("local error {:.3e} times the tolerance", a.error);
                        return Err(self.step_underflow(t, dt, reason));
                    }
                }
                Err(e) => {
                    self.rejected_steps += 1;
                    dt *= 0.25;
                    if dt < 1e-12 {
                        return Err(self.step_underflow(t, dt, e.to_string()));
                    }
                }
            }
        }
    }

    /// Replaces the motion of body `b` (the coupling sets the structure's state over each
    /// window this way).
    pub fn set_motion(&mut self, b: usize, motion: Box<dyn BodyMotion>) {
        self.scene.bodies[b].motion = motion;
    }

    /// Body and probe pressures at the end of an attempt (solved with the attempt's factorised
    /// operator).
    pub fn attempt_pressures(&self, attempt: &Attempt<S>) -> Result<Pressures, SimError> {
        self.solve_pressures(&attempt.snap)
    }

    /// The liquid's added-mass operator on body `b` at the end of an attempt (see
    /// [`Simulation::added_mass_operator`]).
    pub fn attempt_added_mass_operator(
        &self,
        attempt: &Attempt<S>,
        b: usize,
    ) -> Result<Vec<f64>, SimError> {
        self.surface
            .added_mass_operator(&self.scene, &attempt.snap, b)
    }

    /// The liquid's added-mass operator on body `b`'s nodes at the current state: minus the
    /// sensitivity of the nodal pressures to the nodal accelerations (`n` rows by `2 n`
    /// columns, row-major, (r, z) per node; nondimensional, rho R_max), so that the
    /// pressures are `p_rest - S a`.
    pub fn added_mass_operator(&self, b: usize) -> Result<Vec<f64>, SimError> {
        self.surface.added_mass_operator(&self.scene, &self.snap, b)
    }

    /// Added mass of each body for rigid axial translation (the axial force per unit axial
    /// acceleration, with the bubble surface held at zero phi_t). Nondimensional (rho R_max^3).
    pub fn added_mass_z(&self) -> Result<Vec<f64>, SimError> {
        self.surface.added_mass_z(&self.scene, &self.snap)
    }

    /// Bounds the next step (the coupling's structure error control).
    pub fn limit_next_dt(&mut self, dt: f64) {
        self.dt = self.dt.min(dt);
    }

    /// The dt of the last accepted step.
    pub fn last_dt(&self) -> f64 {
        self.last_dt
    }

    /// Pressures at a solved state: the bubble's phi_t data from the Bernoulli update, the
    /// rest from the discretisation.
    fn solve_pressures(&self, s: &Snapshot<S>) -> Result<Pressures, SimError> {
        let nb = self.surface.bubble_nodes();
        let mut phit = vec![0.0; nb];
        for j in 0..nb {
            let u2 = physics::speed_squared(&s.velocity, nb, j);
            phit[j] = physics::eulerian_phi_t(s.dphidt[j], u2);
        }
        self.surface.pressures(&self.scene, s, phit)
    }

    fn maybe_redistribute(&mut self) -> Result<(), SimError> {
        let Some(y) = self
            .surface
            .redistribute(&self.scene, self.steps, &self.snap, &self.y)
        else {
            return Ok(());
        };
        let (k0, snap) = self.evaluate(self.snap.t, &y)?;
        self.y = y;
        self.k0 = k0;
        self.snap = snap;
        self.redistributions += 1;
        self.refresh_pressures()?;
        Ok(())
    }

    /// Recomputes body and probe pressures at the current state if the scene has any.
    fn refresh_pressures(&mut self) -> Result<(), SimError> {
        if self.scene.bodies.is_empty() && self.scene.probes.is_empty() {
            self.pressures = None;
            return Ok(());
        }
        self.pressures = Some(self.solve_pressures(&self.snap)?);
        Ok(())
    }

    /// Body and probe pressures at the current state (`None` without bodies and probes).
    pub fn pressures(&self) -> Option<&Pressures> {
        self.pressures.as_ref()
    }

    /// Diagnostics at the current state: the energy balance (kinetic, ambient, gas, surface,
    /// gravity, less the bodies' work), the poles, the Kelvin impulse and the sphericity.
    pub fn diagnostics(&self) -> Diagnostics {
        let s = &self.snap;
        let sc = &self.scene;
        let b = &sc.bubble;
        let ints = self.surface.integrals(sc, s, &self.y);
        let ke = ints.kinetic_energy;
        let zc = b.center_z;
        let moment = ints.first_moment;
        let v = s.volume;
        let gas_energy = physics::gas_energy(b, self.initial_volume, v, s.gas_pressure);
        // the bodies displace liquid as the bubble does: the work against the far-field
        // pressure of a change of their volume (a deforming body) and the potential of the
        // liquid they displace (a body that sinks or rises) belong to the balance, since the
        // body work counts the whole pressure, its ambient and hydrostatic parts too
        let ambient = (1.0 - b.vapour_pressure) * v + ints.body_volume;
        let surface = b.surface_tension * s.area;
        let gravity = -sc.gravity * (moment + ints.body_first_moment);
        let total = ke + ambient + gas_energy + surface + gravity - self.body_work;
        let req = (3.0 * v / (4.0 * PI)).cbrt();
        // centroid on the vertical through the initial centre
        let zcen = moment / v + zc;
        let sph = self.surface.sphericity_error(&self.y, zcen, req);
        Diagnostics {
            t: s.t,
            dt: self.last_dt,
            volume: v,
            volume_rate: ints.volume_rate,
            equivalent_radius: req,
            z_top: ints.top.z,
            z_bottom: ints.bottom.z,
            uz_top: ints.top.uz,
            uz_bottom: ints.bottom.uz,
            phi_top: ints.top.phi,
            phi_bottom: ints.bottom.phi,
            kelvin_impulse_z: ints.kelvin_impulse_z,
            kinetic_energy: ke,
            ambient_work: ambient,
            gas_energy,
            surface_energy: surface,
            gravity_energy: gravity,
            body_work: self.body_work,
            total_energy: total,
            sphericity_error: sph,
            gas_pressure: s.gas_pressure,
            probe_pressures: self
                .pressures
                .as_ref()
                .map(|p| p.probes.clone())
                .unwrap_or_default(),
        }
    }
}

/// Step-size factor the error controller proposes after an attempt with this error.
pub fn step_factor(error: f64) -> f64 {
    (0.9 * error.max(1e-10).powf(-0.2)).clamp(0.2, 5.0)
}
