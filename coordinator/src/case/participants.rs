//! The participants' inputs of a resolved case: the fluid's (`fluid_bem::input::FluidInput`)
//! and each structure's endpoint in it.

use super::{Resolved, StructureSpec};
use fluid_bem::input::{FluidInput, OutputSettings, SceneInput, StructureEndpoint};

/// The endpoint of a resolved structure spec, with no transport yet (`label` names it in
/// messages).
pub fn structure_endpoint(spec: &StructureSpec, label: String) -> StructureEndpoint {
    StructureEndpoint {
        body: spec.body,
        label,
        nodes_m: spec.nodes_m.clone(),
        body_nodes: spec.body_nodes.clone(),
        body_node_count: spec.body_node_count,
        centre_z_m: spec.centre_z_m,
        ipc: None,
    }
}

/// The fluid's input for a resolved case; structures get no endpoint yet (the caller says
/// where each is served). `None` when a body's motion has no description.
pub fn fluid_input(resolved: &Resolved) -> Option<FluidInput> {
    Some(FluidInput {
        name: resolved.case.name.clone(),
        scales: resolved.scales,
        charge: resolved.charge.clone(),
        output: OutputSettings {
            vtk_interval: resolved.case.output.vtk_interval,
            revolve_segments: resolved.case.output.revolve_segments,
        },
        coupling: resolved.coupling,
        scene: SceneInput::describe(&resolved.scene)?,
        structures: resolved
            .structures
            .iter()
            .map(|s| structure_endpoint(s, format!("'{}'", s.name)))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::super::resolve_str;
    use super::*;
    use fluid_bem::input::IpcEndpoint;

    const MOVING_SPHERE: &str = include_str!("../../../cases/sphere-1.5-moving.toml");
    const PLATE: &str = include_str!("../../../cases/plate-flexible.toml");
    const SENECA: &str = include_str!("../../../cases/seneca-shot1.toml");

    /// Written with `toml::to_string` and read back, a fluid input is the same value (every
    /// f64 bit for bit), and builds the same scene as the resolved case.
    #[test]
    fn fluid_inputs_round_trip_through_toml_exactly() {
        for text in [MOVING_SPHERE, PLATE, SENECA] {
            let resolved = resolve_str(text).unwrap();
            let mut input = fluid_input(&resolved).unwrap();
            for s in &mut input.structures {
                s.ipc = Some(IpcEndpoint {
                    prefix: "bfsi1x2x3".into(),
                    service: format!("bubblefsi/{}", s.body),
                    root: None,
                    step_timeout_s: 600.0,
                    connect_timeout_s: 60.0,
                });
            }
            let text = input.to_toml().unwrap();
            let back = FluidInput::parse(&text).unwrap();
            assert_eq!(back, input, "{text}");
            let scene = back.scene.build();
            assert_eq!(SceneInput::describe(&scene).unwrap(), input.scene);
            assert_eq!(scene.bubble, resolved.scene.bubble);
            assert_eq!(scene.numerics, resolved.scene.numerics);
            for (a, b) in scene.bodies.iter().zip(&resolved.scene.bodies) {
                assert_eq!(a.geometry, b.geometry);
                assert_eq!(a.motion.describe(), b.motion.describe());
            }
        }
    }

    #[test]
    fn unknown_keys_and_unserved_structures_are_refused() {
        let resolved = resolve_str(MOVING_SPHERE).unwrap();
        let input = fluid_input(&resolved).unwrap();
        let text = input.to_toml().unwrap();
        let e = FluidInput::parse(&format!("colour = \"red\"\n{text}")).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let mut unserved = input.clone();
        unserved.structures.clear();
        let e = FluidInput::parse(&unserved.to_toml().unwrap()).unwrap_err();
        assert!(e.to_string().contains("structure-driven"), "{e}");
    }
}
