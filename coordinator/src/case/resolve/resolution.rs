//! Resolution bounds: what the fluid and the structures would allocate and compute for the
//! case's meshes, estimated before anything is built, against a node cap and the machine's
//! memory.
//!
//! The fluid's boundary of n nodes (the bubble's `bubble_segments + 1`, each body's) holds
//! [`DENSE_MATRICES`] dense n x n matrices of f64: the influence matrices H and G (G over all
//! pieces, n x n in all), the mixed system A and its LU factors, and the two cardinal-spline
//! bases of each surface (`odd`, `even`: up to 2 n^2 summed over the surfaces). The solve
//! factorises A every step (2/3 n^3 flops) and assembles H and G (n^2 kernel evaluations
//! times the quadrature points). A structure's FE model is sparse, but its added mass is dense
//! on the m = 2 w equations of its w wetted nodes (the fluid's w x 2w matrix, S P, the block,
//! c W, the capacitance and its LU: ~ 20 w^2 values) and its Woodbury columns B^-1 E are m
//! dense vectors of all its equations.

use crate::case::{invalid, BodyInput, BodyShape, CaseError, StructureKind, StructureSpec};

/// Dense n x n f64 matrices the fluid holds for a boundary of n nodes (module doc).
pub const DENSE_MATRICES: usize = 6;

/// Most boundary nodes the fluid accepts. At 4000 nodes its dense matrices take 0.77 GB and
/// one LU factorisation 4.3e10 flops (~10 s on one core): with the hundreds to thousands of
/// steps of a bubble cycle, a run is already days long. The shipped cases use 50 to 150.
pub const MAX_FLUID_NODES: usize = 4000;

/// The fluid's boundary nodes for the case as given (before any mesh is built, so that a
/// huge `segments` is refused before it is allocated), and the key that contributes most.
pub(super) fn fluid_nodes(bubble_segments: usize, bodies: &[BodyInput]) -> (usize, String) {
    let mut total = bubble_segments.saturating_add(1);
    let mut largest = (total, "numerics.bubble_segments".to_string());
    for (i, bi) in bodies.iter().enumerate() {
        let (nodes, key) = match (bi.shape, bi.segments_or_default()) {
            (BodyShape::Sphere, Some(s)) => (s.saturating_add(1), "segments"),
            // both faces' nodes and the rim's inner nodes
            (BodyShape::Disk, Some(s)) => (
                s.saturating_add(1)
                    .saturating_mul(2)
                    .saturating_add(bi.edge_segments.unwrap_or(2).saturating_sub(1)),
                "segments",
            ),
            _ => (bi.points_m.as_ref().map_or(0, Vec::len), "points_m"),
        };
        total = total.saturating_add(nodes);
        if nodes > largest.0 {
            largest = (nodes, format!("body[{i}].{key}"));
        }
    }
    (total, largest.1)
}

/// Bytes of the fluid's dense matrices for `n` boundary nodes.
pub fn fluid_bytes(n: usize) -> f64 {
    (n as f64).powi(2) * 8.0 * DENSE_MATRICES as f64
}

/// Refuses more than [`MAX_FLUID_NODES`] boundary nodes, naming `key` (the largest
/// contributor) and the estimate.
pub(super) fn check_fluid_nodes(n: usize, key: &str) -> Result<(), CaseError> {
    if n <= MAX_FLUID_NODES {
        return Ok(());
    }
    Err(invalid(
        key,
        format!(
            "the fluid's boundary would have {n} nodes: its dense operators need about {} ({n}^2 x 8 bytes x {DENSE_MATRICES} n x n matrices) and each step an LU factorisation of {:.1e} flops; at most {MAX_FLUID_NODES} nodes are accepted ({}, {:.1e} flops per step)",
            human_bytes(fluid_bytes(n)),
            2.0 / 3.0 * (n as f64).powi(3),
            human_bytes(fluid_bytes(MAX_FLUID_NODES)),
            2.0 / 3.0 * (MAX_FLUID_NODES as f64).powi(3),
        ),
    ))
}

/// Bytes of the dense parts of an FE structure's model (module doc); 0 for a rigid body.
pub fn structure_bytes(spec: &StructureSpec) -> f64 {
    let w = spec.nodes_m.len() as f64;
    let mesh_nodes = match &spec.kind {
        StructureKind::Rigid { .. } => return 0.0,
        StructureKind::FeSphere(s) => {
            (s.circumferential_elements + 1) as f64 * (s.thickness_elements + 1) as f64
        }
        StructureKind::FePlate(p) => {
            (p.radial_elements + 1) as f64 * (p.thickness_elements + 1) as f64
        }
    };
    let equations = 2.0 * mesh_nodes;
    8.0 * (20.0 * w * w + 2.0 * w * equations)
}

/// Refuses a case whose estimated dense storage (the fluid's for `n` nodes and every
/// structure's) exceeds `memory` bytes (the machine's, [`physical_memory`]).
pub(super) fn check_memory(
    n: usize,
    structures: &[StructureSpec],
    memory: f64,
) -> Result<(), CaseError> {
    let fluid = fluid_bytes(n);
    let mut total = fluid;
    let mut largest: Option<(f64, &StructureSpec)> = None;
    for s in structures {
        let b = structure_bytes(s);
        total += b;
        if largest.is_none_or(|(l, _)| b > l) {
            largest = Some((b, s));
        }
    }
    if total <= memory {
        return Ok(());
    }
    let (key, what) = match largest {
        Some((b, s)) if b > fluid => (
            format!("body[{}].segments", s.body),
            format!(
                "structure \"{}\" needs about {} for its dense added mass ({} wetted nodes)",
                s.name,
                human_bytes(b),
                s.nodes_m.len()
            ),
        ),
        _ => (
            "numerics.bubble_segments".to_string(),
            format!(
                "the fluid's {n} boundary nodes need about {}",
                human_bytes(fluid)
            ),
        ),
    };
    Err(invalid(
        &key,
        format!(
            "{what}; with the rest, {} of dense matrices, more than this machine's {} of memory",
            human_bytes(total),
            human_bytes(memory)
        ),
    ))
}

/// The machine's physical memory, bytes (`MemTotal` of /proc/meminfo); none where unknown.
pub(super) fn physical_memory() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Bytes in B, kB, MB, GB, TB (powers of 1000), one decimal.
fn human_bytes(b: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = b;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    format!("{v:.1} {}", units[u])
}
