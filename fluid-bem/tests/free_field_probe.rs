use fluid_bem::bem::Wall;
use fluid_bem::dynamics::Simulation;
use fluid_bem::rayleigh_plesset::RayleighPlesset;
use fluid_bem::scene::*;

#[test]
#[ignore]
fn probe_free_field() {
    for (seg, tol) in [(16usize, 1e-6), (24, 1e-7), (32, 1e-7), (32, 1e-8)] {
        let scene = Scene {
            bubble: BubbleSpec {
                initial_radius: 0.148509,
                center_z: 0.0,
                strength: 100.0,
                polytropic_index: 1.25,
                vapour_pressure: 0.0,
                surface_tension: 0.0,
                segments: seg,
                initial_potential: 0.0,
            },
            gravity: 0.0,
            wall: Wall::None,
            bodies: vec![],
            probes: vec![],
            numerics: Numerics {
                tolerance: tol,
                ..Default::default()
            },
            end_time: 2.1,
        };
        let rp = RayleighPlesset {
            strength: 100.0,
            polytropic_index: 1.25,
            initial_radius: 0.148509,
            vapour_pressure: 0.0,
            surface_tension: 0.0,
        };
        let ref_sol = rp.solve(2.1, 1e-13);
        let interp = |t: f64| {
            let i = ref_sol
                .t
                .partition_point(|&x| x < t)
                .clamp(1, ref_sol.t.len() - 1);
            // cubic Hermite
            let (t0, t1) = (ref_sol.t[i - 1], ref_sol.t[i]);
            let h = t1 - t0;
            let s = (t - t0) / h;
            let (r0, r1, v0, v1) = (
                ref_sol.radius[i - 1],
                ref_sol.radius[i],
                ref_sol.velocity[i - 1],
                ref_sol.velocity[i],
            );
            (2.0 * s.powi(3) - 3.0 * s * s + 1.0) * r0
                + (s.powi(3) - 2.0 * s * s + s) * h * v0
                + (-2.0 * s.powi(3) + 3.0 * s * s) * r1
                + (s.powi(3) - s * s) * h * v1
        };
        let start = std::time::Instant::now();
        let mut sim = Simulation::new(scene).unwrap();
        let e0 = sim.diagnostics().total_energy;
        let (mut maxerr, mut maxsph, mut maxde) = (0.0f64, 0.0f64, 0.0f64);
        let mut rmax = (0.0, 0.0);
        while sim.time() < 2.1 - 1e-12 {
            let ev = sim.step().unwrap();
            let d = sim.diagnostics();
            maxerr = maxerr.max((d.equivalent_radius - interp(d.t)).abs());
            maxsph = maxsph.max(d.sphericity_error * d.equivalent_radius);
            maxde = maxde.max(((d.total_energy - e0) / (4.0 / 3.0 * std::f64::consts::PI)).abs());
            if d.equivalent_radius > rmax.1 {
                rmax = (d.t, d.equivalent_radius);
            }
            if ev.is_some() {
                println!("event {ev:?}");
                break;
            }
        }
        println!("seg {seg} tol {tol:e}: steps {} rej {} wall {:.3}s  max|R-R_RP| {maxerr:.2e} sph {maxsph:.2e} dE {maxde:.2e} rmax {:?} (ref {:?})", sim.steps, sim.rejected_steps, start.elapsed().as_secs_f64(), rmax, ref_sol.max);
    }
}
