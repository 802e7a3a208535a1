//! `resolve`: a parsed case validated and turned into a [`Resolved`] one, part by part: the
//! liquid, the bubble (given, or from its charge) and the scales they set, the wall, the
//! numerics, the bodies with their structures, the probes, the coupling. The parts are
//! validated in that order, each key in its part's order: the first problem is the one reported.

mod bodies;
mod bubble;
mod coupling;
mod liquid;
mod numerics;
mod probes;
mod resolution;
mod structures;
mod wall;

use super::{invalid, parse, positive, CaseError, CaseFile, Resolved, Scales};
use bubble::InitialBubble;
use fluid_bem::bem::Wall;
use fluid_bem::scene::Scene;
use liquid::LiquidProperties;

/// Parses and resolves.
pub fn resolve_str(text: &str) -> Result<Resolved, CaseError> {
    resolve(parse(text)?)
}

/// Validates a parsed case and builds the nondimensional scene.
pub fn resolve(case: CaseFile) -> Result<Resolved, CaseError> {
    // `geometry` has one value so far (GeometryKind): serde refuses any other
    case_name(&case.name)?;
    let liquid = liquid::liquid(&case.liquid)?;
    let bubble = bubble::initial_bubble(&case.bubble, &liquid)?;
    let scales = bubble::scales(&bubble, &liquid)?;
    let end_time = positive("time.end_s", case.time.end_s)? / scales.time_s;
    let wall = wall::wall(case.wall.as_ref(), &bubble, scales.length_m)?;
    let bubble_segments = bubble::segments(&case.numerics)?;
    let (nodes, largest) = resolution::fluid_nodes(bubble_segments, &case.bodies);
    resolution::check_fluid_nodes(nodes, &largest)?;
    let numerics = numerics::numerics(&case.numerics, end_time)?;
    let frame = Frame {
        liquid: &liquid,
        bubble: &bubble,
        scales,
        wall,
    };
    let bodies = bodies::bodies(&case.bodies, &frame)?;
    if let Some(memory) = resolution::physical_memory() {
        let nodes = bubble_segments
            + 1
            + bodies
                .bodies
                .iter()
                .map(|b| b.geometry.len())
                .sum::<usize>();
        resolution::check_memory(nodes, &bodies.structures, memory)?;
    }
    let probes = probes::probes(&case.probes, &bodies, &frame)?;
    let scene = Scene {
        bubble: bubble.spec(&liquid, scales.length_m, bubble_segments),
        gravity: liquid.buoyancy_parameter_squared(scales.length_m),
        wall,
        bodies: bodies.bodies,
        probes,
        numerics,
        end_time,
    };
    let coupling = coupling::coupling_options(&case.coupling, scales.length_m)?;
    let step_timeout_s = coupling::step_timeout_s(&case.coupling)?;
    let stop_grace_s = coupling::stop_grace_s(&case.coupling)?;
    Ok(Resolved {
        case,
        scene,
        scales,
        charge: bubble.charge,
        body_names: bodies.names,
        structures: bodies.structures,
        coupling,
        step_timeout_s,
        stop_grace_s,
    })
}

/// `name`: it names the run directory.
fn case_name(name: &str) -> Result<(), CaseError> {
    if name.trim().is_empty() || name.contains(['/', '\\']) {
        return Err(invalid(
            "name",
            "must be a non-empty name without path separators",
        ));
    }
    Ok(())
}

/// What the bodies and probes are resolved against: the liquid, the bubble's initial state,
/// the scales they set and the wall.
struct Frame<'a> {
    liquid: &'a LiquidProperties,
    bubble: &'a InitialBubble,
    scales: Scales,
    wall: Wall,
}

impl Frame<'_> {
    /// The liquid's pressure at rest at height `z_m`, Pa, as the fluid defines hydrostatics
    /// (the ambient pressure P_o at the bubble's initial centre).
    fn ambient_pressure_at(&self, z_m: f64) -> f64 {
        let l = self.liquid;
        l.ambient_pressure_pa + l.density_kg_m3 * l.gravity_m_s2 * (self.bubble.centre_z_m - z_m)
    }
}
