//! `bubblefsi check`: validates a case and prints the resolved scene.

use super::load_case;
use crate::case::{Resolved, StructureKind};
use crate::CommandError;
use fluid_bem::bem::Wall;
use fluid_bem::coupling::{Acceleration, CouplingOptions, Scheme};
use fluid_bem::scene::ProbeLocation;
use std::fmt::Write;
use std::path::Path;

/// `bubblefsi check CASE`: the case file at `path`, validated and described.
pub fn check(path: &Path) -> Result<String, CommandError> {
    let r = load_case(path)?;
    Ok(describe(&r, &path.display().to_string()))
}

/// The resolved case `r`, read from `source`, as `bubblefsi check` prints it.
pub fn describe(r: &Resolved, source: &str) -> String {
    let s = r.scales;
    let sc = &r.scene;
    let b = &sc.bubble;
    let mut o = String::new();
    let _ = writeln!(o, "case {} ({source}): valid", r.case.name);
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
    for (i, body) in sc.bodies.iter().enumerate() {
        let g = body.geometry.meridian();
        let motion = match r.structures.iter().find(|st| st.body == i) {
            Some(st) => format!(
                "moved by a structure ({}; {} of its {} nodes wetted{})",
                describe_structure(&st.kind),
                st.body_nodes.len(),
                st.body_node_count,
                if st.neutrally_buoyant {
                    format!(
                        "; neutrally buoyant: its weight equals its buoyancy, gravity on its mass {:.6e} m/s^2",
                        st.gravity_m_s2
                    )
                } else {
                    String::new()
                }
            ),
            None => format!("{:?}", body.motion),
        };
        let _ = writeln!(
            o,
            "body {}: {} nodes, {} corners, z from {:.6} to {:.6} R_max, motion {motion}",
            body.name,
            g.len(),
            g.corners.len(),
            g.z.iter().cloned().fold(f64::MAX, f64::min),
            g.z.iter().cloned().fold(f64::MIN, f64::max),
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
    let cap = if n.max_node_density.is_finite() {
        format!(" (node density at most {})", n.max_node_density)
    } else {
        String::new()
    };
    let _ = writeln!(
        o,
        "numerics: tolerance {:e}, dphi_max {}, dt_max {} T, quadrature {}+{} points, redistribute above ratio {}, curvature refinement {}{cap}, jet gap {} R_max",
        n.tolerance, n.dphi_max, n.dt_max, n.quadrature.regular_points, n.quadrature.singular_points, n.redistribute_ratio, n.curvature_refinement, n.jet_gap
    );
    if !r.structures.is_empty() {
        let _ = writeln!(
            o,
            "coupling: {}",
            describe_coupling(&r.coupling, s.length_m)
        );
    }
    let _ = writeln!(
        o,
        "end time: {:.6e} s = {:.6} T",
        sc.end_time * s.time_s,
        sc.end_time
    );
    let (speed, warning) = crate::case::mach::check_lines(r);
    let _ = writeln!(o, "{speed}");
    if let Some(w) = warning {
        let _ = writeln!(o, "warning: {w}");
    }
    o
}

/// One line on the coupling options, SI (`length_m` the length scale).
fn describe_coupling(c: &CouplingOptions, length_m: f64) -> String {
    let scheme = match c.scheme {
        Scheme::Explicit => "explicit".to_string(),
        Scheme::Implicit(Acceleration::Constant { omega }) => {
            format!("implicit, constant relaxation {omega}")
        }
        Scheme::Implicit(Acceleration::Aitken { initial_omega }) => {
            format!("implicit, Aitken (first relaxation {initial_omega})")
        }
        Scheme::Implicit(Acceleration::IqnIls {
            initial_omega,
            reuse,
        }) => format!(
            "implicit, IQN-ILS (first relaxation {initial_omega}, columns of {reuse} past windows)"
        ),
    };
    let implicit = match c.scheme {
        Scheme::Explicit => String::new(),
        Scheme::Implicit(_) => format!(
            ", tolerance {:e} relative + {:e}, at most {} iterations, {} retries with half the window",
            c.relative_tolerance, c.absolute_tolerance, c.max_iterations, c.non_convergence_retries
        ),
    };
    format!(
        "{scheme}{}{implicit}, structure tolerance {:.4e} m",
        if c.added_mass { " + added mass" } else { "" },
        c.structure_tolerance * length_m
    )
}

/// One line on a structure, SI.
fn describe_structure(kind: &StructureKind) -> String {
    match kind {
        StructureKind::Rigid { mass_kg } => format!("rigid body of {mass_kg:e} kg"),
        StructureKind::FeSphere(fe) => format!(
            "FE hollow sphere, outer radius {:e} m, wall {:e} m, E = {:e} Pa, {} x {} elements",
            fe.radius_m,
            fe.thickness_m,
            fe.youngs_modulus_pa,
            fe.circumferential_elements,
            fe.thickness_elements
        ),
        StructureKind::FePlate(fe) => format!(
            "FE plate, flexible and clamped at r = {:e} m, {:e} m thick, E = {:e} Pa, {:e} kg/m^3, {} x {} elements, wetted {:?}",
            fe.flexible_radius_m,
            fe.thickness_m,
            fe.youngs_modulus_pa,
            fe.density_kg_m3,
            fe.radial_elements,
            fe.thickness_elements,
            fe.wetted_faces
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../cases/{name}.toml"))
    }

    #[test]
    fn a_coupled_case_is_described_with_its_structure_and_coupling() {
        let text = check(&case("sphere-1.5-flexible")).unwrap();
        assert!(
            text.contains(
                "motion moved by a structure (FE hollow sphere, outer radius 1.774289e0 m"
            ) && text.contains("65 of its 65 nodes wetted"),
            "{text}"
        );
        let coupling = text
            .lines()
            .find(|l| l.starts_with("coupling: "))
            .unwrap_or_else(|| panic!("no coupling line: {text}"));
        assert!(
            coupling.contains("implicit, IQN-ILS")
                && coupling.contains("+ added mass")
                && coupling.contains("at most 50 iterations, 2 retries"),
            "{coupling}"
        );
        // a neutrally buoyant shell: its weight over its mass, 9.81 m/s^2 times the 23 383 kg of
        // water its 64 facets enclose over its 82 251 kg
        let text = std::fs::read_to_string(case("sphere-1.5-flexible"))
            .unwrap()
            .replace(
                "mass_kg = 82251.0",
                "mass_kg = 82251.0\nneutrally_buoyant = true",
            );
        let neutral = describe(
            &crate::case::resolve_str(&text).unwrap(),
            "sphere-1.5-flexible, neutrally buoyant",
        );
        assert!(
            neutral.contains(
                "neutrally buoyant: its weight equals its buoyancy, gravity on its mass 2.78886"
            ),
            "{neutral}"
        );
        // a fixed body needs no coupling: none is described
        let fixed = check(&case("sphere-1.5-fixed")).unwrap();
        assert!(!fixed.contains("coupling:"), "{fixed}");
    }
}
