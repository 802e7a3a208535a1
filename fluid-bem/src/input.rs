//! The fluid process's own input: the nondimensional scene, its scales, the coupling options
//! and where each structure is served. The coordinator resolves the user's case file into a
//! [`FluidInput`] and writes it (`fluid.toml` in the run directory, with `toml::to_string`);
//! `fluid-bem run FILE` reads it back with [`FluidInput::parse`] (unknown keys refused). The
//! numbers go through TOML exactly (shortest round-trip decimals), so a run from the file and a
//! run from the resolved case in one process are the same run, bit for bit.

use crate::bem::Wall;
use crate::coupling::{CouplingOptions, InterfaceState, WindowMotion};
use crate::scales::{ChargeResolution, Scales};
use crate::scene::{
    Body, BodyGeometry, BodyMotion, BodyShape, BubbleSpec, Fixed, Numerics, PrescribedTranslation,
    Probe, Scene,
};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Everything the fluid process needs to run, nondimensional except `scales`, `charge` and the
/// structures' wetted nodes (SI, as the structures serve them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidInput {
    /// The case's name (summary.json, logs).
    pub name: String,
    /// The reference scales (the only SI of the scene).
    pub scales: Scales,
    /// The charge the bubble was resolved from, if any (for summary.json).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<ChargeResolution>,
    /// What the run directory receives.
    pub output: OutputSettings,
    /// Coupling scheme and tolerances (unused without structures).
    pub coupling: CouplingOptions,
    /// The nondimensional scene.
    pub scene: SceneInput,
    /// One per structure-driven body, in body order.
    #[serde(default, rename = "structure", skip_serializing_if = "Vec::is_empty")]
    pub structures: Vec<StructureEndpoint>,
}

/// What the run directory receives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSettings {
    /// A ParaView surface every this many steps (0: none; the first and last always when > 0).
    pub vtk_interval: usize,
    /// Azimuthal segments of the revolved surfaces (0: meridian lines only).
    pub revolve_segments: usize,
}

/// The scene as data: [`Scene`] with each body's motion described rather than boxed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneInput {
    /// The bubble.
    pub bubble: BubbleSpec,
    /// rho g R_max / P_o (0: no gravity).
    pub gravity: f64,
    /// Whether a rigid wall bounds the liquid at z = 0.
    pub wall: Wall,
    /// Time at which the run ends, R_max sqrt(rho / P_o).
    pub end_time: f64,
    /// Numerical settings.
    pub numerics: Numerics,
    /// The bodies, in node order after the bubble.
    #[serde(default, rename = "body", skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodyInput>,
    /// The pressure probes.
    #[serde(default, rename = "probe", skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<Probe>,
}

/// A body: its name, its meridian at rest and what moves it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyInput {
    /// Name for outputs and messages.
    pub name: String,
    /// What moves it.
    pub motion: MotionInput,
    /// Reference meridian (at rest), R_max.
    pub geometry: BodyGeometry,
}

/// What moves a body, as data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum MotionInput {
    /// Held fixed ([`Fixed`]).
    Fixed,
    /// [`PrescribedTranslation`]: axial velocity history (nondimensional times, velocities).
    Prescribed {
        /// Sample times, increasing, R_max sqrt(rho / P_o).
        times: Vec<f64>,
        /// Axial velocity at each sample time, sqrt(P_o / rho).
        velocities: Vec<f64>,
    },
    /// Moved by a structure over the coupling protocol (at rest until its first reply).
    Structure,
}

impl MotionInput {
    /// The motion this describes for a body of reference `shape` (a structure-driven body
    /// starts at rest).
    pub fn build(&self, shape: &BodyShape) -> Box<dyn BodyMotion> {
        match self {
            MotionInput::Fixed => Box::new(Fixed),
            MotionInput::Prescribed { times, velocities } => Box::new(PrescribedTranslation {
                times: times.clone(),
                velocities: velocities.clone(),
            }),
            MotionInput::Structure => {
                let values = shape.dimension() * shape.len();
                let rest = InterfaceState {
                    displacement: vec![0.0; values],
                    velocity: vec![0.0; values],
                    acceleration: None,
                };
                Box::new(WindowMotion {
                    t0: 0.0,
                    t1: 1.0,
                    start: rest.clone(),
                    end: rest,
                })
            }
        }
    }
}

/// A structure-driven body and the structure that moves it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureEndpoint {
    /// Index of the body in [`SceneInput::bodies`].
    pub body: usize,
    /// How the structure is named in messages (the body's name, and its process when known).
    pub label: String,
    /// The wetted nodes (r, z) the structure must serve, m, in the body's order.
    pub nodes_m: Vec<[f64; 2]>,
    /// The body node of each wetted node (a plate moves part of its disk).
    pub body_nodes: Vec<usize>,
    /// The number of the body's nodes.
    pub body_node_count: usize,
    /// The body's reference centre on the axis, m (the size the node check scales with).
    pub centre_z_m: f64,
    /// Where the structure is served over iceoryx2; `None` when the caller links the structure
    /// itself (in the same process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ipc: Option<IpcEndpoint>,
}

/// An iceoryx2 service of the coupling protocol (`docs/PROTOCOL.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IpcEndpoint {
    /// The run's iceoryx2 prefix (its own domain).
    pub prefix: String,
    /// The service base name (`bubblefsi/<body>`).
    pub service: String,
    /// The iceoryx2 root folder (`None`: iceoryx2's default, `/tmp/iceoryx2/`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub root: Option<PathBuf>,
    /// How long one step may take before an alive structure counts as hung, s.
    pub step_timeout_s: f64,
    /// How long the structure may take to start serving, s.
    pub connect_timeout_s: f64,
}

/// A fluid input file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// Not TOML, or not the schema of a fluid input.
    #[error("{0}")]
    Toml(#[from] toml::de::Error),
    /// Keys that do not fit together (a structure of a body that does not exist, ...).
    #[error("{0}")]
    Invalid(String),
}

impl FluidInput {
    /// Reads a fluid input (TOML), refusing unknown keys and inconsistent references.
    pub fn parse(text: &str) -> Result<Self, InputError> {
        let input: FluidInput = toml::from_str(text)?;
        input.check()?;
        Ok(input)
    }

    /// The file's text.
    pub fn to_toml(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(self)
    }

    fn check(&self) -> Result<(), InputError> {
        let bad = |m: String| Err(InputError::Invalid(m));
        let bodies = &self.scene.bodies;
        for (i, b) in bodies.iter().enumerate() {
            let g = &b.geometry;
            if g.r.len() != g.z.len() || g.r.len() < 2 {
                return bad(format!(
                    "body {i} ('{}'): r and z must be of equal length, at least 2",
                    b.name
                ));
            }
        }
        let driven: Vec<usize> = bodies
            .iter()
            .enumerate()
            .filter(|(_, b)| b.motion == MotionInput::Structure)
            .map(|(i, _)| i)
            .collect();
        let served: Vec<usize> = self.structures.iter().map(|s| s.body).collect();
        if driven != served {
            return bad(format!(
                "the structure-driven bodies are {driven:?} but [[structure]] entries name {served:?}"
            ));
        }
        for s in &self.structures {
            let n = bodies[s.body].geometry.r.len();
            if s.body_node_count != n
                || s.body_nodes.len() != s.nodes_m.len()
                || s.body_nodes.iter().any(|&j| j >= n)
            {
                return bad(format!(
                    "structure {}: body_nodes must list one node of body {} (of {n}) per wetted node",
                    s.label, s.body
                ));
            }
        }
        Ok(())
    }
}

impl SceneInput {
    /// The scene this describes.
    pub fn build(&self) -> Scene {
        Scene {
            bubble: self.bubble.clone(),
            gravity: self.gravity,
            wall: self.wall,
            bodies: self
                .bodies
                .iter()
                .map(|b| {
                    let geometry = BodyShape::Meridian(b.geometry.clone());
                    Body {
                        name: b.name.clone(),
                        motion: b.motion.build(&geometry),
                        geometry,
                    }
                })
                .collect(),
            probes: self.probes.clone(),
            numerics: self.numerics.clone(),
            end_time: self.end_time,
        }
    }

    /// A scene as data; `None` when a body's motion has no description (a motion written in
    /// code, not one of [`MotionInput`]'s) or a body is a triangulated surface (not yet in the
    /// file).
    pub fn describe(scene: &Scene) -> Option<SceneInput> {
        let bodies = scene
            .bodies
            .iter()
            .map(|b| {
                Some(BodyInput {
                    name: b.name.clone(),
                    motion: b.motion.describe()?,
                    geometry: match &b.geometry {
                        BodyShape::Meridian(g) => g.clone(),
                        BodyShape::Surface(_) => return None,
                    },
                })
            })
            .collect::<Option<Vec<_>>>()?;
        Some(SceneInput {
            bubble: scene.bubble.clone(),
            gravity: scene.gravity,
            wall: scene.wall,
            end_time: scene.end_time,
            numerics: scene.numerics.clone(),
            bodies,
            probes: scene.probes.clone(),
        })
    }
}

impl FluidInput {
    /// The names of the bodies, in order.
    pub fn body_names(&self) -> Vec<String> {
        self.scene.bodies.iter().map(|b| b.name.clone()).collect()
    }
}
