//! `bubblefsi check`: validates a case and prints the resolved scene.

use super::load_case;
use crate::CommandError;
use fluid_bem::bem::Wall;
use fluid_bem::scene::ProbeLocation;
use std::fmt::Write;
use std::path::Path;

pub fn check(path: &Path) -> Result<String, CommandError> {
    let r = load_case(path)?;
    let s = r.scales;
    let sc = &r.scene;
    let b = &sc.bubble;
    let mut o = String::new();
    let _ = writeln!(o, "case {} ({}): valid", r.case.name, path.display());
    let _ = writeln!(
        o,
        "scales: R_max = {:.6e} m (free field, energy balance), P_o = {:.6e} Pa, T = {:.6e} s",
        s.length_m, s.pressure_pa, s.time_s
    );
    if let Some(c) = &r.charge {
        let _ = writeln!(
            o,
            "charge: {} by similitude ({}): R_max = {:.6e} m, period = {:.6e} s -> R0 = {:.6e} m, P_g0 = {:.6e} Pa",
            c.explosive, c.source, c.similitude_max_radius_m, c.similitude_period_s, c.initial_radius_m, c.initial_gas_pressure_pa
        );
    }
    let _ = writeln!(
        o,
        "bubble: R0 = {:.6} R_max at z = {:.6} R_max, strength P_g0/P_o = {:.6}, k = {}, P_v/P_o = {:.3e}, sigma/(P_o R_max) = {:.3e}, {} segments",
        b.initial_radius, b.center_z, b.strength, b.polytropic_index, b.vapour_pressure, b.surface_tension, b.segments
    );
    let _ = writeln!(
        o,
        "gravity: buoyancy parameter delta = sqrt(rho g R_max / P_o) = {:.6}",
        sc.gravity.sqrt()
    );
    let _ = writeln!(
        o,
        "wall: {}",
        if sc.wall == Wall::PlaneZ0 {
            format!("rigid plane z = 0 (standoff {:.6} R_max)", b.center_z)
        } else {
            "none".into()
        }
    );
    for body in &sc.bodies {
        let g = &body.geometry;
        let _ = writeln!(
            o,
            "body {}: {} nodes, {} corners, z from {:.6} to {:.6} R_max, motion {:?}",
            body.name,
            g.len(),
            g.corners.len(),
            g.z.iter().cloned().fold(f64::MAX, f64::min),
            g.z.iter().cloned().fold(f64::MIN, f64::max),
            body.motion
        );
    }
    for p in &sc.probes {
        let _ = match &p.location {
            ProbeLocation::BodyNode { body, node } => writeln!(
                o,
                "probe {}: node {} of body {}",
                p.name, node, sc.bodies[*body].name
            ),
            ProbeLocation::Liquid { r, z } => writeln!(
                o,
                "probe {}: liquid point r = {:.6}, z = {:.6} R_max",
                p.name, r, z
            ),
        };
    }
    let n = &sc.numerics;
    let _ = writeln!(
        o,
        "numerics: tolerance {:e}, dphi_max {}, dt_max {} T, quadrature {}+{} points, redistribute above ratio {}, jet gap {} R_max",
        n.tolerance, n.dphi_max, n.dt_max, n.quadrature.regular_points, n.quadrature.singular_points, n.redistribute_ratio, n.jet_gap
    );
    let _ = writeln!(
        o,
        "end time: {:.6e} s = {:.6} T",
        sc.end_time * s.time_s,
        sc.end_time
    );
    Ok(o)
}
