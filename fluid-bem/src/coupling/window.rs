//! The coupled step: one window of the fluid and its structures, tried again shorter when the
//! fluid fails on the structures' motion, its local error is too large or the coupling does
//! not converge; the coupling iterations inside a window (explicit, relaxed, Aitken, IQN-ILS)
//! and the commit of fluid and structures. Generic over the fluid's discretisation.

use super::{
    difference, norm, pressures_without_added_mass, structure_step_factor, Acceleration,
    CoupledBody, CouplingError, CouplingOptions, CouplingStats, InterfaceState, Scheme,
    WindowMotion,
};
use crate::dynamics::{stepper::step_factor, Discretisation, Event, Simulation};

/// A window tried again from its start with a shorter step: why, and by what factor.
struct Retry {
    factor: f64,
    problem: String,
}

/// Advances the coupled system by one window. Returns the fluid's event, if any; the
/// windows, iterations and retries are counted in `stats`.
///
/// A window is tried again from its start, shorter, when the fluid fails on the structure's
/// motion (a quarter), when its first attempt's local error is above the tolerance (the step
/// controller's factor) and when the coupling has not converged (half, up to
/// `non_convergence_retries` times); below 1e-12 T the run stops.
pub fn coupled_step<S: Discretisation>(
    sim: &mut Simulation<S>,
    bodies: &mut [CoupledBody],
    opts: &CouplingOptions,
    stats: &mut CouplingStats,
) -> Result<Option<Event>, CouplingError> {
    sim.check_step_budget()?;
    let t = sim.time();
    let step = sim.steps as u64;
    if opts.added_mass {
        if let Some(b) = bodies.iter().find(|b| !b.link.accepts_added_mass()) {
            return Err(CouplingError::AddedMassRefused {
                name: b.link.name(),
            });
        }
    }
    let mut dt = sim.proposed_dt();
    // exchanges with the structures in this window, across retries with a smaller dt (the
    // structure sees one sequence of iterations per window, restarting from its checkpoint)
    let mut exchanges: u32 = 0;
    let mut last_problem = String::from("none recorded");
    let mut non_convergence_retries: u32 = 0;
    loop {
        if dt < 1e-12 {
            return Err(CouplingError::WindowUnderflow {
                step,
                t,
                dt,
                reason: last_problem,
                cause: sim.surface_diagnosis().unwrap_or_else(|| {
                    "an unphysical structure response, e.g. wrong units or mass, or an unstable bubble surface".into()
                }),
            });
        }
        let retry = match try_window(
            sim,
            bodies,
            opts,
            stats,
            WindowStart {
                step,
                t,
                dt,
                non_convergence_retries,
            },
            &mut exchanges,
        )? {
            WindowOutcome::Committed(event) => return Ok(event),
            WindowOutcome::Retry(retry) => retry,
            WindowOutcome::NotConverged { iterations, worst } => {
                if non_convergence_retries >= opts.non_convergence_retries {
                    return Err(CouplingError::NotConverged {
                        step,
                        t,
                        iterations,
                        residual: worst,
                        retries: non_convergence_retries,
                    });
                }
                tracing::debug!(
                    "window {step} at t = {t:.6e}, dt = {dt:.3e}: no convergence in {iterations} iterations (residual {worst:.3e}); trying half the step"
                );
                non_convergence_retries += 1;
                stats.non_convergence_retries += 1;
                Retry {
                    factor: 0.5,
                    problem: format!(
                        "the coupling did not converge in {iterations} iterations (residual {worst:.3e})"
                    ),
                }
            }
        };
        last_problem = retry.problem;
        sim.rejected_steps += 1;
        dt *= retry.factor;
    }
}

/// Where a window starts and how often it has already been retried for non-convergence.
#[derive(Clone, Copy)]
struct WindowStart {
    step: u64,
    t: f64,
    dt: f64,
    non_convergence_retries: u32,
}

enum WindowOutcome {
    Committed(Option<Event>),
    Retry(Retry),
    NotConverged { iterations: u32, worst: f64 },
}

/// One window from its start: the coupling iterations until the structures' end states are
/// a fixed point (one exchange when explicit), then the commit of fluid and structures.
fn try_window<S: Discretisation>(
    sim: &mut Simulation<S>,
    bodies: &mut [CoupledBody],
    opts: &CouplingOptions,
    stats: &mut CouplingStats,
    start: WindowStart,
    exchanges: &mut u32,
) -> Result<WindowOutcome, CouplingError> {
    let WindowStart { step, t, dt, .. } = start;
    let mut inputs: Vec<InterfaceState> = bodies.iter().map(|b| b.predict(dt)).collect();
    // per body, this window's history of (input, output)
    let mut history: Vec<Vec<(Vec<f64>, Vec<f64>)>> = vec![Vec::new(); bodies.len()];
    let mut omegas: Vec<f64> = vec![0.0; bodies.len()];
    // the added-mass operators of this window (formed on its first fluid attempt; a lagged
    // operator changes how fast the iterations converge, not what they converge to)
    let mut operators: Vec<Vec<f64>> = Vec::new();
    let max_iterations = opts.max_iterations.max(1);
    // the implicit scheme's acceleration (None: explicit, one exchange per window)
    let implicit = match opts.scheme {
        Scheme::Explicit => None,
        Scheme::Implicit(acceleration) => Some(acceleration),
    };
    let mut worst = 0.0f64;
    for iteration in 0..max_iterations {
        for (b, input) in bodies.iter().zip(&inputs) {
            sim.set_motion(
                b.body,
                Box::new(WindowMotion {
                    t0: t,
                    t1: t + dt,
                    start: b.state.clone(),
                    end: input.clone(),
                }),
            );
        }
        let attempt = match sim.attempt(dt) {
            Ok(a) => a,
            Err(e) => {
                tracing::debug!("window {step} at t = {t:.6e}, dt = {dt:.3e}, iteration {iteration}: fluid attempt failed: {e}");
                return Ok(WindowOutcome::Retry(Retry {
                    factor: 0.25,
                    problem: format!("the fluid failed on the structure's motion: {e}"),
                }));
            }
        };
        if iteration == 0 && attempt.error > 1.0 {
            tracing::debug!(
                "window {step} at t = {t:.6e}: dt = {dt:.3e} rejected, error {:.3e}",
                attempt.error
            );
            return Ok(WindowOutcome::Retry(Retry {
                factor: step_factor(attempt.error),
                problem: format!("local error {:.3e} times the tolerance", attempt.error),
            }));
        }
        let pressures = sim.attempt_pressures(&attempt)?;
        if opts.added_mass && operators.is_empty() {
            for b in bodies.iter() {
                operators.push(sim.attempt_added_mass_operator(&attempt, b.body)?);
            }
        }
        let mut converged = true;
        worst = 0.0;
        let mut outputs = Vec::with_capacity(bodies.len());
        for (bi, b) in bodies.iter_mut().enumerate() {
            let p = &pressures.bodies[b.body];
            let out = if opts.added_mass {
                let a_in = inputs[bi].acceleration.as_ref().ok_or_else(|| {
                    CouplingError::NoAccelerations {
                        name: b.link.name(),
                    }
                })?;
                let op = &operators[bi];
                let rest = pressures_without_added_mass(p, op, a_in);
                b.link.advance(step, t, dt, *exchanges, &rest, Some(op))
            } else {
                b.link.advance(step, t, dt, *exchanges, p, None)
            }
            .map_err(|source| CouplingError::Structure {
                name: b.link.name(),
                source,
            })?;
            let (x_in, x_out) = (inputs[bi].flat(), out.flat());
            let rn = norm(&difference(&x_out, &x_in));
            let bound = opts.relative_tolerance * norm(&x_out) + opts.absolute_tolerance;
            worst = worst.max(rn / bound.max(1e-300));
            if rn > bound {
                converged = false;
            }
            history[bi].push((x_in, x_out));
            outputs.push(out);
        }
        *exchanges += 1;
        // explicit, or converged: commit the window
        let Some(acceleration) = implicit.filter(|_| !converged) else {
            stats.windows += 1;
            stats.iterations += u64::from(iteration + 1);
            stats.max_iterations = stats.max_iterations.max(iteration + 1);
            let event = sim.commit_with_pressures(attempt, Some(pressures))?;
            let mut factor = structure_step_factor(&history, &outputs, opts.structure_tolerance);
            if start.non_convergence_retries > 0 {
                // the proposed step was too long for the coupling: do not go straight back
                factor = factor.min(1.0);
            }
            sim.limit_next_dt(dt * factor);
            for (bi, (b, out)) in bodies.iter_mut().zip(outputs).enumerate() {
                b.link
                    .accept(step)
                    .map_err(|source| CouplingError::Structure {
                        name: b.link.name(),
                        source,
                    })?;
                if implicit.is_none() {
                    b.record_explicit_mismatch(&history[bi][0], step, t + dt)?;
                }
                b.acceleration = match &out.acceleration {
                    Some(a) => a.clone(),
                    None => out
                        .velocity
                        .iter()
                        .zip(&b.state.velocity)
                        .map(|(v1, v0)| (v1 - v0) / dt)
                        .collect(),
                };
                b.state = out;
                if let Some(Acceleration::IqnIls { reuse, .. }) = implicit {
                    b.keep_columns(&history[bi], reuse);
                }
            }
            return Ok(WindowOutcome::Committed(event));
        };
        for (bi, b) in bodies.iter().enumerate() {
            let next = b.next_input(acceleration, &history[bi], &mut omegas[bi]);
            inputs[bi] = InterfaceState::from_flat(&next, b.state.acceleration.is_some());
        }
    }
    Ok(WindowOutcome::NotConverged {
        iterations: max_iterations,
        worst,
    })
}
