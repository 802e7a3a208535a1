//! Output: structure.pvd and .vtu steps, probe histories. (Format checks against the VTK XML
//! description in docs/REFERENCES.md s. 12.)

use struct_fe::io::vtk::PvdWriter;
use struct_fe::*;

#[test]
fn pvd_and_vtu_files_describe_the_run() {
    let mesh = PlateMesh::simple(1.0, 0.05, 6, 2).generate().unwrap();
    let mut spec = ModelSpec::new(mesh, vec![Material::isotropic("steel", 200e9, 0.3, 7850.0)]);
    spec.supports = vec![Support::clamp("edge")];
    spec.wetted_group = Some("bottom".into());
    let model = Model::new(spec).unwrap();
    let centre = model.mesh.group_nodes("centre_bottom").unwrap();
    let n_wet = model.wetted.nodes_rz_m.len();
    let mut s = TransientSolver::new(
        model,
        TimeScheme::GeneralizedAlpha { rho_inf: 0.8 },
        &vec![0.0; n_wet],
        InitialState::Rest,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("struct-fe-output-{}", std::process::id()));
    let mut w = PvdWriter::new(&dir).unwrap();
    let mut history = Vec::new();
    for k in 0..3 {
        if k > 0 {
            s.advance(1e-4, &vec![1e4; n_wet]).unwrap();
        }
        history.push((s.time_s(), s.probe_displacements_m(&centre)[0]));
        w.write_step(
            s.time_s(),
            &s.model().mesh,
            &s.nodal_displacements_m(),
            &s.nodal_velocities_m_s(),
            &s.element_stresses_pa(),
        )
        .unwrap();
    }
    // pressure on the bottom pushes the centre up
    assert!(history[2].1[1] > history[1].1[1] && history[1].1[1] > 0.0);
    let pvd = std::fs::read_to_string(dir.join("structure.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3);
    assert!(pvd.contains(r#"file="structure_00002.vtu""#));
    let vtu = std::fs::read_to_string(dir.join("structure_00002.vtu")).unwrap();
    assert!(vtu.contains(r#"NumberOfPoints="21" NumberOfCells="12""#));
    assert_eq!(vtu.matches("<DataArray").count(), 8);
    let types = vtu
        .split("Name=\"types\" format=\"ascii\">")
        .nth(1)
        .unwrap();
    assert_eq!(
        types
            .split("</DataArray>")
            .next()
            .unwrap()
            .split_whitespace()
            .filter(|t| *t == "9")
            .count(),
        12
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
