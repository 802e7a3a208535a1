//! Issue 5 on the seed paper's deforming plate, `cases/plate-flexible.toml` run as
//! `bubblefsi run --structure in-process` runs it (the BEM liquid, struct-fe's clamped plate
//! built from the case's structure file, implicit coupling with the added-mass operator, no
//! Rayleigh damping):
//!
//! - acceptance 3: it runs undamped to jet touchdown;
//! - acceptance 1 (third point): the total energy of liquid, gas and plate drifts by less
//!   than 0.5 % of the initial energy up to touchdown;
//! - acceptance 2 (the plate's trend, the paper's Figure 3b): the plate's centre and the point
//!   at half the flexible radius are first pushed away from the growing bubble, and turn
//!   toward it near the bubble's maximum size (above 90 % of the largest volume); the centre's
//!   displacement in the collapse is largest at touchdown. The paper then finds the plate
//!   pushed away again during the collapse, its largest displacement at touchdown away from
//!   the bubble; this plate (97 lbm/ft^2 over R_max / 32: about ten times steel's density,
//!   its wet period about five bubble periods) is drawn toward the collapsing bubble up to
//!   touchdown instead, because its displacement follows the time integral of the impulse of
//!   the liquid's pressure, not the pressure itself (cases/README.md, the issue note). The
//!   test states what the model gives, so that a change in it is seen.

use bubblefsi_tests::{case_text, run_in_process};
use coordinator::io::figures::displacement_events;
use fluid_bem::case::resolve_str;
use fluid_bem::driver::{Observer, Stop};
use fluid_bem::dynamics::{Diagnostics, Event, Simulation};
use fluid_bem::scene::ProbeLocation;

const CASE: &str = "plate-flexible.toml";

/// Time, bubble volume and the axial displacement of the probes' nodes.
struct Record {
    nodes: Vec<(usize, usize)>,
    reference: Vec<f64>,
    t: Vec<f64>,
    volume: Vec<f64>,
    uz: Vec<Vec<f64>>,
}

impl Observer for Record {
    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), String> {
        let bodies = &sim.snapshot().bodies;
        if self.reference.is_empty() {
            self.reference = self.nodes.iter().map(|&(b, j)| bodies[b].z[j]).collect();
        }
        self.t.push(d.t);
        self.volume.push(d.volume);
        for (k, &(b, j)) in self.nodes.iter().enumerate() {
            self.uz[k].push(bodies[b].z[j] - self.reference[k]);
        }
        Ok(())
    }
}

#[test]
fn undamped_plate_runs_to_touchdown_keeps_energy_and_follows_the_bubble() {
    let resolved = resolve_str(&case_text(CASE)).unwrap();
    let names: Vec<String> = resolved
        .scene
        .probes
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let nodes: Vec<(usize, usize)> = resolved
        .scene
        .probes
        .iter()
        .map(|p| match p.location {
            ProbeLocation::BodyNode { body, node } => (body, node),
            ProbeLocation::Liquid { .. } => panic!("{CASE}: probes on the plate"),
        })
        .collect();
    assert_eq!(names, ["plate-centre", "plate-half"]);
    let fe = &resolved.case.bodies[0].structure.as_ref().unwrap();
    assert_eq!(fe.rayleigh_alpha_per_s.unwrap_or(0.0), 0.0);
    assert_eq!(fe.rayleigh_beta_s.unwrap_or(0.0), 0.0);
    let (time_s, length_m) = (resolved.scales.time_s, resolved.scales.length_m);
    let mut rec = Record {
        uz: vec![Vec::new(); nodes.len()],
        nodes,
        reference: Vec::new(),
        t: Vec::new(),
        volume: Vec::new(),
    };
    let report = run_in_process(resolved, "plate-flexible", &mut rec);
    // touchdown, undamped
    let Ok(Stop::Event(Event::JetImpact { time, .. })) = report.outcome else {
        panic!("expected jet touchdown, got {:?}", report.outcome)
    };
    let s = &report.summary;
    println!(
        "touchdown at {:.3} ms after {} windows, {:.2} coupling iterations per window; energy drift {:.2e}",
        time * time_s * 1e3,
        s.run.steps,
        s.run.coupling_iterations.unwrap_or(0.0),
        s.energy.max_relative_drift
    );
    assert!(
        s.energy.max_relative_drift.abs() < 5e-3,
        "{}",
        s.energy.max_relative_drift
    );

    for (k, name) in names.iter().enumerate() {
        let events = displacement_events(&rec.t, &rec.uz[k], &rec.volume);
        for e in &events {
            println!(
                "{name}: {} at {:.3} ms, uz = {:+.3} mm, then {:+}, V / V_max = {:.3}",
                e.event,
                e.t_s * time_s * 1e3,
                e.uz_m * length_m * 1e3,
                e.then,
                e.volume_fraction
            );
        }
        // the plate is above the bubble: up (+1) is away from it
        assert_eq!(events[0].then, 1, "{name}: first pushed away");
        let turn = events
            .iter()
            .find(|e| e.event == "turn")
            .unwrap_or_else(|| panic!("{name}: never turns toward the bubble"));
        assert_eq!(turn.then, -1, "{name}");
        assert!(
            turn.volume_fraction > 0.9,
            "{name}: turns toward the bubble at V / V_max = {}",
            turn.volume_fraction
        );
    }
    // the centre: after its turn, its largest displacement toward the bubble is at touchdown
    let centre = &rec.uz[0];
    let lowest = centre.iter().cloned().fold(f64::MAX, f64::min);
    assert_eq!(lowest, *centre.last().unwrap());
    assert!(lowest < 0.0);
}
