//! `[[probe]]`: pressure probes, at a point of the liquid or at a body's nearest node.

use super::bodies::ResolvedBodies;
use super::Frame;
use crate::case::{invalid, meridian_point, CaseError, ProbeInput};
use fluid_bem::bem::Wall;
use fluid_bem::scene::{Probe, ProbeLocation};

/// Validates the probes and places them on the resolved `bodies`.
pub(super) fn probes(
    inputs: &[ProbeInput],
    bodies: &ResolvedBodies,
    frame: &Frame,
) -> Result<Vec<Probe>, CaseError> {
    let length = frame.scales.length_m;
    let mut probes = Vec::new();
    for (i, p) in inputs.iter().enumerate() {
        let key = format!("probe[{i}]");
        let (r, z) = meridian_point(&format!("{key}.at_m"), &p.at_m)?;
        let (r, z) = (r / length, z / length);
        let location = match &p.body {
            Some(name) => {
                let bi = bodies.names.iter().position(|n| n == name).ok_or_else(|| {
                    invalid(&format!("{key}.body"), format!("no body named \"{name}\""))
                })?;
                let g = bodies.bodies[bi].geometry.meridian();
                let node = (0..g.len())
                    .min_by(|&a, &b| {
                        let da = (g.r[a] - r).hypot(g.z[a] - z);
                        let db = (g.r[b] - r).hypot(g.z[b] - z);
                        da.total_cmp(&db)
                    })
                    .expect("bodies have nodes");
                ProbeLocation::BodyNode { body: bi, node }
            }
            None => {
                if frame.wall == Wall::PlaneZ0 && z < 0.0 {
                    return Err(invalid(&format!("{key}.at_m"), "lies below the wall"));
                }
                ProbeLocation::Liquid { r, z }
            }
        };
        if p.name.is_empty()
            || !p
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(invalid(
                &format!("{key}.name"),
                "use letters, digits, '-' and '_' only (it names a CSV column)",
            ));
        }
        probes.push(Probe {
            name: p.name.clone(),
            location,
        });
    }
    Ok(probes)
}
