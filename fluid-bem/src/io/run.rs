//! Runs a fluid input into a run directory: the one place where a simulation, its outputs
//! and its summary meet. Used by the `fluid-bem` binary and, in process, by the coordinator.

use super::output::{write_summary, OutputError, RunWriter};
use crate::coupling::{CoupledBody, CouplingError, CouplingStats, StructureLink};
use crate::driver::{drive_coupled, Observer, ObserverError, RunError, Stop, Tracker};
use crate::dynamics::{Diagnostics, Simulation};
use crate::input::FluidInput;
use crate::scene::Scene;
use crate::summary::{build, RunFacts, RunStatus, Summary};
use std::path::Path;
use std::time::Instant;

/// Forwards each step to two observers.
struct Both<'a, 'b> {
    a: &'a mut dyn Observer,
    b: &'b mut dyn Observer,
}

impl Observer for Both<'_, '_> {
    fn on_step(&mut self, sim: &Simulation, d: &Diagnostics) -> Result<(), ObserverError> {
        self.a.on_step(sim, d)?;
        self.b.on_step(sim, d)
    }
    fn stop_requested(&self) -> Option<String> {
        self.a.stop_requested().or_else(|| self.b.stop_requested())
    }
}

/// Why a run directory could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// Not one structure link per structure-driven body.
    #[error("{links} structure links for {bodies} structure-driven bodies")]
    LinkCount {
        /// Links given.
        links: usize,
        /// Structure-driven bodies of the input.
        bodies: usize,
    },
    /// An output of the run directory could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The result of a run whose outputs were written.
pub struct RunReport {
    /// The summary, as written to `summary.json`.
    pub summary: Summary,
    /// How the run ended.
    pub outcome: Result<Stop, RunError>,
    /// The run's nondimensional summary numbers.
    pub tracker: Tracker,
}

/// The facts of a run of `input` before its first step.
fn facts<'a>(input: &'a FluidInput, scene: &Scene) -> RunFacts<'a> {
    let probe_names: Vec<String> = scene.probes.iter().map(|p| p.name.clone()).collect();
    let probe_hydrostatic_pa: Vec<f64> = (0..scene.probes.len())
        .map(|i| scene.probe_hydrostatic_pressure(i) * input.scales.pressure_pa)
        .collect();
    RunFacts {
        case_name: &input.name,
        scales: input.scales,
        charge: input.charge.as_ref(),
        probe_names,
        probe_hydrostatic_pa,
        wall_s: 0.0,
        steps: 0,
        rejected_steps: 0,
        redistributions: 0,
        fluid_nodes: 0,
    }
}

/// The summary of a run of `input` that failed outside the fluid's steps (a structure that
/// could not be reached, a fluid process that died): status "failed" and `error`.
pub fn failed_summary(input: &FluidInput, error: String) -> Summary {
    let scene = input.scene.build();
    build(
        &Err(RunError::Start(error)),
        &Tracker::default(),
        &facts(input, &scene),
    )
}

/// Runs a fluid input, writing every output but `case.resolved.toml` into `dir`, with one
/// structure link per structure-driven body (in the order of `input.structures`); `extra`
/// sees every step too (progress). Returns Err only when the run directory itself cannot be
/// written.
pub fn run_fluid_to_dir(
    input: &FluidInput,
    dir: &Path,
    extra: &mut dyn Observer,
    links: Vec<Box<dyn StructureLink>>,
) -> Result<RunReport, RunDirError> {
    if links.len() != input.structures.len() {
        return Err(RunDirError::LinkCount {
            links: links.len(),
            bodies: input.structures.len(),
        });
    }
    let start = Instant::now();
    let mut writer = RunWriter::create(dir, input)?;
    let scene = input.scene.build();
    let coupling = input.coupling;
    let structures = &input.structures;
    let mut facts = facts(input, &scene);
    let mut stats = CouplingStats::default();
    let mut round_trip_s = 0.0;
    let mut solve_s = Some(0.0);
    let (outcome, tracker, sim) = match Simulation::new(scene) {
        Ok(mut sim) => {
            let mut coupled = Vec::new();
            let mut failure = None;
            for (spec, mut link) in structures.iter().zip(links) {
                let p0 = sim
                    .pressures()
                    .map(|p| p.bodies[spec.body].clone())
                    .unwrap_or_default();
                let operator = if coupling.added_mass && link.accepts_added_mass() {
                    match sim.added_mass_operator(spec.body) {
                        Ok(op) => Some(op),
                        Err(e) => {
                            failure = Some(RunError::Simulation(e));
                            break;
                        }
                    }
                } else {
                    None
                };
                match link.initialize(&p0, operator.as_deref()) {
                    Ok(state0) => coupled.push(CoupledBody::new(
                        spec.body,
                        spec.body_node_count,
                        link,
                        state0.acceleration,
                    )),
                    Err(source) => {
                        failure = Some(RunError::Coupling(CouplingError::Structure {
                            name: link.name(),
                            source,
                        }));
                        break;
                    }
                }
            }
            let (outcome, tracker) = match failure {
                Some(e) => (Err(e), Tracker::default()),
                None => {
                    let mut both = Both {
                        a: &mut writer,
                        b: extra,
                    };
                    drive_coupled(&mut sim, &mut both, &mut coupled, &coupling, &mut stats)
                }
            };
            round_trip_s = coupled.iter().map(|c| c.link.round_trip_seconds()).sum();
            solve_s = coupled
                .iter()
                .map(|c| c.link.solve_seconds())
                .sum::<Option<f64>>();
            (outcome, tracker, Some(sim))
        }
        Err(e) => (Err(RunError::Simulation(e)), Tracker::default(), None),
    };
    if let Some(sim) = &sim {
        facts.steps = sim.steps;
        facts.rejected_steps = sim.rejected_steps;
        facts.redistributions = sim.redistributions;
        facts.fluid_nodes = sim.n_nodes();
    }
    let finish = writer.finish(sim.as_ref());
    facts.wall_s = start.elapsed().as_secs_f64();
    let mut summary = build(&outcome, &tracker, &facts);
    if !structures.is_empty() {
        summary.run.coupling_windows = Some(stats.windows);
        summary.run.coupling_iterations = Some(stats.mean_iterations());
        summary.run.max_coupling_iterations = Some(stats.max_iterations);
        summary.run.coupling_retries = Some(stats.non_convergence_retries);
        summary.run.structure_round_trip_s = Some(round_trip_s);
        summary.run.fluid_s = Some(facts.wall_s - round_trip_s);
        summary.run.structure_s = solve_s;
        summary.run.exchange_s = solve_s.map(|s| (round_trip_s - s).max(0.0));
    }
    if let Err(e) = &finish {
        summary.status = RunStatus::Failed;
        summary.error = Some(format!("output: {e}"));
    }
    write_summary(dir, &summary)?;
    Ok(RunReport {
        summary,
        outcome,
        tracker,
    })
}
