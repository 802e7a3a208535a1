//! The string-valued keys of a structure file (`kind`, `surface.geometry`, `fe.mesh`,
//! `fe.formulation`, `fe.mass_matrix`, `fe.initial_state`): every spelling is read and written
//! back as it was, and any other value is refused with a message that names the key, the line
//! and the values the key takes.

use struct_fe::config::{
    self, FeFormulation, FeInitialState, FeMassMatrix, FeMesh, StructureFileKind, SurfaceGeometry,
};

const PLATE: &str = r#"kind = "fe"
[fe]
mesh = "plate"
formulation = "incompatible-modes"
mass_matrix = "consistent"
initial_state = "rest"
[fe.material]
youngs_modulus_pa = 200e9
poisson_ratio = 0.3
density_kg_m3 = 7850
[fe.plate]
flexible_radius_m = 0.5
thickness_m = 0.00625
radial_elements = 4
thickness_elements = 1
"#;

const RIGID: &str = r#"kind = "rigid"
[rigid]
mass_kg = 1.0
centre_of_mass_m = [0.0, 0.0, 0.0]
inertia_kg_m2 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
gravity_m_s2 = [0.0, 0.0, 0.0]
dofs = ["fixed", "fixed", "free", "fixed", "fixed", "fixed"]
[surface]
geometry = "axisymmetric"
nodes_m = [[0.0, 1.0], [1.0, 0.0], [0.0, -1.0]]
"#;

/// The message of a file that does not parse.
fn refusal(text: &str) -> String {
    config::parse(text).expect_err("refused").to_string()
}

/// Each of `values` in place of `key = "default"` in `base` is read, and written back as it
/// was.
fn read_and_written_back(base: &str, key: &str, default: &str, values: &[&str]) {
    for value in values {
        let text = base.replace(
            &format!("{key} = \"{default}\""),
            &format!("{key} = \"{value}\""),
        );
        let file = config::parse(&text).unwrap_or_else(|e| panic!("{key} = {value}: {e}"));
        let written = toml::to_string(&file).unwrap();
        assert!(
            written.contains(&format!("{key} = \"{value}\"")),
            "{key} = \"{value}\" written as:\n{written}"
        );
        assert_eq!(config::parse(&written).unwrap(), file);
    }
}

#[test]
fn every_spelling_is_read_and_written_back_unchanged() {
    let kinds: Vec<_> = StructureFileKind::ALL.iter().map(|v| v.as_str()).collect();
    read_and_written_back(PLATE, "kind", "fe", &kinds);
    let meshes: Vec<_> = FeMesh::ALL.iter().map(|v| v.as_str()).collect();
    read_and_written_back(PLATE, "mesh", "plate", &meshes);
    let formulations: Vec<_> = FeFormulation::ALL.iter().map(|v| v.as_str()).collect();
    read_and_written_back(PLATE, "formulation", "incompatible-modes", &formulations);
    let masses: Vec<_> = FeMassMatrix::ALL.iter().map(|v| v.as_str()).collect();
    read_and_written_back(PLATE, "mass_matrix", "consistent", &masses);
    let starts: Vec<_> = FeInitialState::ALL.iter().map(|v| v.as_str()).collect();
    read_and_written_back(PLATE, "initial_state", "rest", &starts);
    let geometries: Vec<_> = SurfaceGeometry::ALL.iter().map(|v| v.as_str()).collect();
    read_and_written_back(RIGID, "geometry", "axisymmetric", &geometries);
    // the spellings of the files written so far
    assert_eq!(
        [
            StructureFileKind::Rigid.as_str(),
            StructureFileKind::Fe.as_str(),
            SurfaceGeometry::Axisymmetric.as_str(),
            SurfaceGeometry::ThreeDimensional.as_str(),
            FeMesh::Plate.as_str(),
            FeMesh::Sphere.as_str(),
            FeMesh::Gmsh.as_str(),
            FeFormulation::IncompatibleModes.as_str(),
            FeFormulation::BBar.as_str(),
            FeFormulation::Plain.as_str(),
            FeMassMatrix::Consistent.as_str(),
            FeMassMatrix::Lumped.as_str(),
            FeInitialState::Rest.as_str(),
            FeInitialState::StaticEquilibrium.as_str(),
        ],
        [
            "rigid",
            "fe",
            "axisymmetric",
            "3d",
            "plate",
            "sphere",
            "gmsh",
            "incompatible-modes",
            "b-bar",
            "plain",
            "consistent",
            "lumped",
            "rest",
            "static-equilibrium",
        ]
    );
}

#[test]
fn an_unknown_value_is_refused_naming_the_key_the_line_and_the_values() {
    let cases = [
        (
            PLATE.replace("kind = \"fe\"", "kind = \"elastic\""),
            "line 1, column 8: kind = \"elastic\": expected \"rigid\" or \"fe\"",
        ),
        (
            PLATE.replace("mesh = \"plate\"", "mesh = \"disk\""),
            "line 3, column 8: fe.mesh = \"disk\": expected \"plate\", \"sphere\" or \"gmsh\"",
        ),
        (
            PLATE.replace("formulation = \"incompatible-modes\"", "formulation = \"q4\""),
            "line 4, column 15: fe.formulation = \"q4\": expected \"incompatible-modes\", \"b-bar\" or \"plain\"",
        ),
        (
            PLATE.replace("mass_matrix = \"consistent\"", "mass_matrix = \"diagonal\""),
            "line 5, column 15: fe.mass_matrix = \"diagonal\": expected \"consistent\" or \"lumped\"",
        ),
        (
            PLATE.replace("initial_state = \"rest\"", "initial_state = \"moving\""),
            "line 6, column 17: fe.initial_state = \"moving\": expected \"rest\" or \"static-equilibrium\"",
        ),
        (
            RIGID.replace("geometry = \"axisymmetric\"", "geometry = \"2d\""),
            "line 9, column 12: surface.geometry = \"2d\": expected \"axisymmetric\" or \"3d\"",
        ),
    ];
    for (text, message) in cases {
        assert_eq!(refusal(&text), message);
    }
    // a value of another type is refused by the schema, with its line
    let e = refusal(&PLATE.replace("mesh = \"plate\"", "mesh = 3"));
    assert!(e.starts_with("line 3, column 8: "), "{e}");
    // the string parser names the key the same way
    assert_eq!(
        "q4".parse::<FeFormulation>().unwrap_err().to_string(),
        "fe.formulation = \"q4\": expected \"incompatible-modes\", \"b-bar\" or \"plain\""
    );
}
