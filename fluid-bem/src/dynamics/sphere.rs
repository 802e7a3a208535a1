//! A bubble that stays a sphere in an unbounded liquid: the liquid's boundary as one mode,
//! the radius R and the surface potential phi_s, with the boundary-value problem solved in
//! closed form (phi = phi_s R / r outside, so dR/dt = dphi/dn = -phi_s / R). Through the
//! shared [`Simulation`](super::Simulation) it is the Rayleigh-Plesset equation, so it tests
//! the core (gas law, vapour, surface tension, Bernoulli update, integrator, energies) on its
//! own, without the boundary-element method.
//!
//! State vector: `[R, phi_s]` (one node, one position component).

use super::{
    Discretisation, Event, Pole, Pressures, SimError, Snapshot, SurfaceIntegrals, SurfaceMotion,
};
use crate::scene::{Scene, SurfaceKinematics};
use std::f64::consts::PI;

/// The one-mode spherical bubble (no bodies, no wall, no gravity, no probes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SphericalBubble;

/// Why a scene cannot be run as a spherical bubble.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NotSpherical {
    /// The scene has bodies or probes.
    #[error("a spherical bubble has no bodies and no probes")]
    BodiesOrProbes,
    /// The scene has a wall or gravity.
    #[error("a bubble near a wall or under gravity does not stay a sphere")]
    WallOrGravity,
}

/// The boundary-value problem of the spherical bubble, solved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphericalSolution {
    /// Radius R, R_max.
    pub radius: f64,
    /// Potential on the surface.
    pub potential: f64,
    /// Normal velocity into the liquid, dR/dt = -phi_s / R.
    pub normal_velocity: f64,
}

impl SphericalBubble {
    /// The one-mode discretisation of `scene`, refused for a scene whose bubble would not stay
    /// a sphere (bodies, a wall, gravity) or that asks for liquid pressures (probes).
    pub fn new(scene: &Scene) -> Result<Self, NotSpherical> {
        if !scene.bodies.is_empty() || !scene.probes.is_empty() {
            return Err(NotSpherical::BodiesOrProbes);
        }
        if scene.wall != crate::bem::Wall::None || scene.gravity != 0.0 {
            return Err(NotSpherical::WallOrGravity);
        }
        Ok(SphericalBubble)
    }
}

impl Discretisation for SphericalBubble {
    type Solution = SphericalSolution;

    fn bubble_nodes(&self) -> usize {
        1
    }

    fn initial_state(&self, scene: &Scene) -> Vec<f64> {
        vec![scene.bubble.initial_radius, scene.bubble.initial_potential]
    }

    fn constrain(&self, _: &mut [f64]) {}

    fn solve(
        &self,
        _: &Scene,
        _: f64,
        y: &[f64],
        _: &[SurfaceKinematics],
    ) -> Result<SphericalSolution, SimError> {
        let (radius, potential) = (y[0], y[1]);
        Ok(SphericalSolution {
            radius,
            potential,
            normal_velocity: -potential / radius,
        })
    }

    fn volume(&self, s: &SphericalSolution) -> f64 {
        4.0 / 3.0 * PI * s.radius.powi(3)
    }

    fn area(&self, s: &SphericalSolution) -> f64 {
        4.0 * PI * s.radius * s.radius
    }

    fn surface_motion(&self, scene: &Scene, s: &SphericalSolution) -> SurfaceMotion {
        SurfaceMotion {
            velocity: vec![s.normal_velocity],
            curvature: vec![2.0 / s.radius],
            z: vec![scene.bubble.center_z],
        }
    }

    fn pressures(&self, _: &Scene, _: &Snapshot<Self>, _: Vec<f64>) -> Result<Pressures, SimError> {
        Ok(Pressures::default())
    }

    /// A spherical bubble has no bodies.
    fn added_mass_operator(
        &self,
        _: &Scene,
        _: &Snapshot<Self>,
        b: usize,
    ) -> Result<Vec<f64>, SimError> {
        panic!("a spherical bubble has no body {b}")
    }

    fn added_mass_z(&self, _: &Scene, _: &Snapshot<Self>) -> Result<Vec<f64>, SimError> {
        Ok(Vec::new())
    }

    /// Kinetic energy `-1/2 phi_s dR/dt 4 pi R^2 = 2 pi R^3 (dR/dt)^2`; no Kelvin impulse, no
    /// first moment.
    fn integrals(&self, scene: &Scene, snap: &Snapshot<Self>, _: &[f64]) -> SurfaceIntegrals {
        let s = &snap.solution;
        let area = 4.0 * PI * s.radius * s.radius;
        let zc = scene.bubble.center_z;
        SurfaceIntegrals {
            kinetic_energy: -0.5 * s.potential * s.normal_velocity * area,
            volume_rate: s.normal_velocity * area,
            top: Pole {
                z: zc + s.radius,
                uz: s.normal_velocity,
                phi: s.potential,
            },
            bottom: Pole {
                z: zc - s.radius,
                uz: -s.normal_velocity,
                phi: s.potential,
            },
            ..SurfaceIntegrals::default()
        }
    }

    fn sphericity_error(&self, y: &[f64], _: f64, radius: f64) -> f64 {
        (y[0] - radius).abs() / radius
    }

    fn detect_event(&self, _: &Scene, _: &Snapshot<Self>, _: &[f64]) -> Option<Event> {
        None
    }

    fn redistribute(&self, _: &Scene, _: usize, _: &Snapshot<Self>, _: &[f64]) -> Option<Vec<f64>> {
        None
    }

    fn surface_diagnosis(&self, _: &[f64]) -> Option<String> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver::{drive, Observer, ObserverError, Stop};
    use crate::dynamics::{Diagnostics, Simulation};
    use crate::rayleigh_plesset::{RayleighPlesset, RpSolution};
    use crate::scene::BubbleSpec;
    use proptest::prelude::*;

    fn scene(bubble: BubbleSpec, tolerance: f64, end_time: f64) -> Scene {
        Scene::free_field(bubble, tolerance, end_time)
    }

    fn bubble(strength: f64, k: f64, r0: f64, vapour: f64, sigma: f64) -> BubbleSpec {
        BubbleSpec {
            initial_radius: r0,
            center_z: 0.0,
            strength,
            polytropic_index: k,
            vapour_pressure: vapour,
            surface_tension: sigma,
            segments: 0,
            initial_potential: 0.0,
        }
    }

    /// Largest |R - R_RP| over the accepted steps.
    struct RadiusError<'a> {
        rp: &'a RpSolution,
        worst: f64,
        steps: usize,
    }

    impl Observer<SphericalBubble> for RadiusError<'_> {
        fn on_step(
            &mut self,
            sim: &Simulation<SphericalBubble>,
            d: &Diagnostics,
        ) -> Result<(), ObserverError> {
            let r = sim.state()[0];
            assert_eq!(d.equivalent_radius, (3.0 * d.volume / (4.0 * PI)).cbrt());
            self.worst = self.worst.max((r - self.rp.radius_at(d.t)).abs());
            self.steps += 1;
            Ok(())
        }
    }

    /// The reference bubble of docs/REFERENCES.md s. 1 (eps = 100, k = 1.25,
    /// R0 = 0.148509: R_max = 1 at t = 0.994327, the minimum R0 at twice that), through the
    /// shared core, against the independent Rayleigh-Plesset integration of
    /// `rayleigh_plesset` (its own Dormand-Prince on (R, R'), tolerance 1e-13, checked there
    /// against that table). The core integrates (R, phi_s) at a local tolerance of 1e-10 in
    /// about 300 steps: R(t) at every step and the extreme radii agree to 1e-8 (measured: 4e-10;
    /// the BEM's free-field test asks 5e-4 of a meridian of 64 nodes). The times of the
    /// extrema are located by the driver's cubic Hermite interpolation of V between steps up to
    /// dt_max = 0.02 apart, an O(dt^4) ~ 2e-7 error at a flat maximum: they agree to 1e-6.
    #[test]
    fn a_spherical_bubble_through_the_core_follows_rayleigh_plesset() {
        let b = bubble(100.0, 1.25, 0.148509, 0.0, 0.0);
        let rp = RayleighPlesset::from(&b);
        let end = 2.1;
        let reference = rp.solve(end, 1e-13);
        let (t_max, r_max) = reference.max.unwrap();
        let (t_min, r_min) = reference.min.unwrap();
        let sc = scene(b, 1e-10, end);
        let surface = SphericalBubble::new(&sc).unwrap();
        let mut sim = Simulation::with_discretisation(sc, surface).unwrap();
        let mut obs = RadiusError {
            rp: &reference,
            worst: 0.0,
            steps: 0,
        };
        let (outcome, tracker) = drive(&mut sim, &mut obs);
        assert_eq!(outcome.unwrap(), Stop::EndTime);
        let (bt_max, bv_max) = tracker.max_volume.unwrap();
        let (bt_min, bv_min) = tracker.first_min_volume.unwrap();
        let radius = crate::driver::Tracker::radius_of;
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        println!(
            "R_max {} ({r_max}) at {bt_max} ({t_max}); R_min {} ({r_min}) at {bt_min} ({t_min}); max |R - R_RP| {:.2e} over {} steps; energy drift {:.2e}",
            radius(bv_max),
            radius(bv_min),
            obs.worst,
            obs.steps,
            tracker.max_energy_drift
        );
        assert!(obs.worst < 1e-8, "R(t) off by {:.2e}", obs.worst);
        assert!(rel(radius(bv_max), r_max) < 1e-8);
        assert!(rel(radius(bv_min), r_min) < 1e-8);
        assert!(rel(bt_max, t_max) < 1e-6);
        assert!(rel(bt_min, t_min) < 1e-6);
        // the period of docs/REFERENCES.md s. 1
        assert!(rel(bt_min, 2.0 * 0.994327) < 2e-5);
        assert!(tracker.max_energy_drift < 1e-8);
    }

    /// A bubble in equilibrium (gas and vapour balance the ambient pressure and the surface
    /// tension, p_g = 1 - p_v + 2 s / R0) given a small outward speed v0 oscillates about R0
    /// at the linear (Minnaert, with surface tension) frequency of the Rayleigh-Plesset
    /// equation, w^2 R0^2 = 3 k p_g - 2 s / R0: a reference in closed form, not integrated. At
    /// an amplitude of 1e-4 R0 the nonlinear shift of the period is ~1e-8; the extrema's times
    /// come from the driver's Hermite interpolation (O(dt^4) ~ 2e-7): half a period to 1e-5.
    #[test]
    fn a_small_oscillation_has_the_linear_frequency() {
        for (k, vapour, sigma) in [(1.4f64, 0.0, 0.0), (1.0, 0.02, 0.0), (1.25, 0.01, 0.05)] {
            let r0 = 1.0;
            let pg = 1.0 - vapour + 2.0 * sigma / r0;
            let omega = (3.0 * k * pg - 2.0 * sigma / r0).sqrt() / r0;
            let period = 2.0 * PI / omega;
            let v0 = 1e-4 * r0 * omega;
            let mut b = bubble(pg, k, r0, vapour, sigma);
            b.initial_potential = -r0 * v0;
            let sc = scene(b, 1e-10, period);
            let surface = SphericalBubble::new(&sc).unwrap();
            let mut sim = Simulation::with_discretisation(sc, surface).unwrap();
            let (outcome, tracker) = drive(&mut sim, &mut crate::driver::NoObserver);
            assert_eq!(outcome.unwrap(), Stop::EndTime);
            let (t_max, v_max) = tracker.max_volume.unwrap();
            let (t_min, _) = tracker.first_min_volume.unwrap();
            let r_max = crate::driver::Tracker::radius_of(v_max);
            println!(
                "k {k}: half period {} ({}), amplitude {:.6e}",
                t_min - t_max,
                period / 2.0,
                r_max - r0
            );
            assert!(((t_min - t_max) / (period / 2.0) - 1.0).abs() < 1e-5);
            assert!(((r_max - r0) / (v0 / omega) - 1.0).abs() < 1e-3);
        }
    }

    /// An attempt commits nothing; committing an accepted attempt is what a step does, bit for
    /// bit; the step budget stops the run.
    #[test]
    fn attempts_commits_and_the_step_budget() {
        let b = bubble(100.0, 1.25, 0.148509, 0.0, 0.0);
        let mut sc = scene(b.clone(), 1e-8, 2.0);
        sc.numerics.max_steps = 5;
        let mut a = Simulation::with_discretisation(sc, SphericalBubble).unwrap();
        let mut sc = scene(b, 1e-8, 2.0);
        sc.numerics.max_steps = 5;
        let mut s = Simulation::with_discretisation(sc, SphericalBubble).unwrap();
        for _ in 0..5 {
            let before = a.state().to_vec();
            let attempt = a.attempt(a.proposed_dt()).unwrap();
            assert_eq!(a.state(), &before[..]);
            assert!(attempt.error <= 1.0);
            assert_eq!(a.commit(attempt).unwrap(), None);
            assert_eq!(s.step().unwrap(), None);
            assert_eq!(a.state(), s.state());
            assert_eq!(a.diagnostics(), s.diagnostics());
        }
        assert_eq!(s.steps, 5);
        assert!(matches!(s.step(), Err(SimError::MaxSteps { steps: 5, .. })));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Energy identities of the core on any spherical bubble (gas, vapour, surface
        /// tension, isothermal or adiabatic): the total energy (kinetic 2 pi R^3 R'^2, ambient,
        /// gas, surface) is conserved through a cycle within the integrator's tolerance, the
        /// kinetic energy is that of Rayleigh-Plesset, and dV/dt is 4 pi R^2 R'.
        #[test]
        fn a_spherical_bubble_conserves_its_energy(
            r0 in 0.1f64..0.3,
            k in 1.0f64..1.4,
            vapour in 0.0f64..0.05,
            sigma in 0.0f64..0.01,
        ) {
            let eps = RayleighPlesset::strength_for_unit_max(r0, k);
            let b = bubble(eps, k, r0, vapour, sigma);
            let sc = scene(b.clone(), 1e-9, 2.2);
            let surface = SphericalBubble::new(&sc).unwrap();
            let mut sim = Simulation::with_discretisation(sc, surface).unwrap();
            let e0 = sim.initial_energy();
            let scale = crate::driver::energy_scale(vapour);
            let mut worst: f64 = 0.0;
            while sim.time() < 2.2 * (1.0 - 1e-12) {
                prop_assert_eq!(sim.step().unwrap(), None);
                let d = sim.diagnostics();
                let (r, phi) = (sim.state()[0], sim.state()[1]);
                let rdot = -phi / r;
                worst = worst.max(((d.total_energy - e0) / scale).abs());
                prop_assert!((d.kinetic_energy - 2.0 * PI * r.powi(3) * rdot * rdot).abs()
                    <= 1e-12 * (1.0 + d.kinetic_energy));
                prop_assert!((d.volume_rate - 4.0 * PI * r * r * rdot).abs()
                    <= 1e-12 * (1.0 + d.volume_rate.abs()));
                prop_assert_eq!(d.kelvin_impulse_z, 0.0);
            }
            prop_assert!(worst < 1e-6, "energy drift {:.2e}", worst);
        }
    }
}
