//! `[wall]`: a rigid plane z = 0 (image kernel), or none.

use super::InitialBubble;
use crate::case::{invalid, CaseError, WallInput, WallKind};
use fluid_bem::bem::Wall;

/// The scene's wall; the bubble must start above it (`length_m` the length scale, m).
pub(super) fn wall(
    w: Option<&WallInput>,
    bubble: &InitialBubble,
    length_m: f64,
) -> Result<Wall, CaseError> {
    let wall = match w {
        None => Wall::None,
        Some(WallInput {
            kind: WallKind::RigidPlane,
        }) => Wall::PlaneZ0,
    };
    let (zc_m, r0_m) = (bubble.centre_z_m, bubble.radius_m);
    if wall == Wall::PlaneZ0 && zc_m - r0_m < -1e-12 * length_m {
        return Err(invalid("bubble.center_m", format!("the bubble (radius {r0_m} m) overlaps the wall z = 0: its centre is at z = {zc_m} m")));
    }
    Ok(wall)
}
