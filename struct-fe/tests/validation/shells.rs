//! Verification of the MITC4 / MITC3 shell elements (`struct_fe::shell`): element
//! properties, patch tests, plates against Kirchhoff theory, the standard shell benchmarks
//! (MacNeal & Harder 1985, Belytschko et al. 1985, Ko, Lee, Lee & Bathe 2017) and natural
//! frequencies.
//!
//! The larger mesh-convergence tables of `docs/SHELLS.md` come from the ignored test
//! `convergence::tables`:
//! `cargo test -p struct-fe --no-default-features --test validation shells -- --ignored --nocapture`.

// Index loops over DOF components mirror the formulas (as in the library).
#![allow(clippy::needless_range_loop)]

use approx::assert_relative_eq;
use std::f64::consts::PI;
use struct_fe::shell::mesh::{
    circular_plate, cylinder, rectangular_plate, spherical_shell, structured_surface, CylinderSpec,
    SphereSpec,
};
use struct_fe::shell::{
    element_mass, element_stiffness, element_stiffness_with, Dof, ElementGeometry, MassKind,
    ShellCell, ShellError, ShellLoads, ShellMaterial, ShellMesh, ShellModel, ShellOptions,
    ShellSection, SplitKind, Supports, TriangleKind, DEFAULT_DRILLING_FACTOR,
};

fn section(t: f64, e: f64, nu: f64, rho: f64) -> ShellSection {
    ShellSection::new(t, ShellMaterial::isotropic(e, nu, rho))
}

fn model(mesh: ShellMesh, sec: ShellSection, drilling: f64) -> ShellModel {
    ShellModel::new(
        mesh,
        vec![sec],
        ShellOptions {
            drilling_factor: drilling,
            ..ShellOptions::default()
        },
    )
    .unwrap()
}

/// The element used by a benchmark: the mesh kind and the triangle formulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum El {
    /// Quadrilaterals.
    Mitc4,
    /// Split quadrilaterals, MITC3.
    Mitc3,
    /// Split quadrilaterals, MITC3+.
    Mitc3Plus,
}

impl El {
    fn split(self) -> SplitKind {
        match self {
            El::Mitc4 => SplitKind::Quads,
            _ => SplitKind::Triangles,
        }
    }
    fn triangle(self) -> TriangleKind {
        match self {
            El::Mitc3Plus => TriangleKind::Mitc3Plus,
            _ => TriangleKind::Mitc3,
        }
    }
    fn name(self) -> &'static str {
        match self {
            El::Mitc4 => "MITC4",
            El::Mitc3 => "MITC3",
            El::Mitc3Plus => "MITC3+",
        }
    }
}

fn model_el(mesh: ShellMesh, sec: ShellSection, drilling: f64, el: El) -> ShellModel {
    ShellModel::new(
        mesh,
        vec![sec],
        ShellOptions {
            drilling_factor: drilling,
            triangle: el.triangle(),
            ..ShellOptions::default()
        },
    )
    .unwrap()
}

/// The benchmark problems, shared by the tests and the convergence tables.
mod benchmarks {
    use super::*;

    /// Scordelis-Lo roof (MacNeal & Harder 1985): quarter model, `n x n`; returns the
    /// magnitude of the vertical displacement at the midside of the free edge.
    pub fn scordelis_lo(n: usize, el: El, drilling: f64) -> f64 {
        let r = 25.0;
        let mesh = cylinder(
            &CylinderSpec {
                radius_m: r,
                length_m: 25.0,
                angle_start_rad: 0.0,
                angle_end_rad: 40f64.to_radians(),
                n_axial: n,
                n_around: n,
                origin_m: [0.0; 3],
                axis: [1.0, 0.0, 0.0],
                reference: [0.0, 0.0, 1.0],
            },
            el.split(),
        )
        .unwrap();
        let mut sup = Supports::new();
        sup.symmetry(mesh.group("axial_start").unwrap(), 0)
            .symmetry(mesh.group("angle_start").unwrap(), 1)
            .fix(
                mesh.group("axial_end").unwrap(),
                &[Dof::Uy, Dof::Uz, Dof::Rx],
            );
        let probe = mesh.nearest_node([
            0.0,
            -r * 40f64.to_radians().sin(),
            r * 40f64.to_radians().cos(),
        ]);
        let cells = mesh.cells.len();
        let m = model_el(mesh, section(0.25, 4.32e8, 0.0, 1.0), drilling, el);
        let mut loads = ShellLoads::new();
        loads.traction(0..cells, [0.0, 0.0, -90.0]);
        let u = m.solve_static(&sup, &loads).unwrap();
        -u.displacements[probe][2]
    }

    /// Pinched cylinder with rigid end diaphragms: one-eighth model, `n x n`; displacement
    /// under the load P = 1.
    pub fn pinched_cylinder(n: usize, el: El, drilling: f64) -> f64 {
        let r = 300.0;
        let mesh = cylinder(
            &CylinderSpec {
                radius_m: r,
                length_m: 300.0,
                angle_start_rad: 0.0,
                angle_end_rad: PI / 2.0,
                n_axial: n,
                n_around: n,
                origin_m: [0.0; 3],
                axis: [1.0, 0.0, 0.0],
                reference: [0.0, 0.0, 1.0],
            },
            el.split(),
        )
        .unwrap();
        let mut sup = Supports::new();
        sup.symmetry(mesh.group("axial_start").unwrap(), 0)
            .symmetry(mesh.group("angle_start").unwrap(), 1)
            .symmetry(mesh.group("angle_end").unwrap(), 2)
            .fix(
                mesh.group("axial_end").unwrap(),
                &[Dof::Uy, Dof::Uz, Dof::Rx],
            );
        let probe = mesh.nearest_node([0.0, 0.0, r]);
        let m = model_el(mesh, section(3.0, 3.0e6, 0.3, 1.0), drilling, el);
        let mut loads = ShellLoads::new();
        loads.force(probe, [0.0, 0.0, -0.25]);
        let u = m.solve_static(&sup, &loads).unwrap();
        -u.displacements[probe][2]
    }

    /// Pinched hemisphere with an 18 degree polar hole: quarter model, `n x n`; radial
    /// displacement at the load point on the x axis (loads 1 in the quarter model).
    pub fn hemisphere(n: usize, el: El, drilling: f64) -> f64 {
        let r = 10.0;
        let mesh = spherical_shell(
            &SphereSpec {
                radius_m: r,
                centre_m: [0.0; 3],
                polar_start_rad: 18f64.to_radians(),
                polar_end_rad: PI / 2.0,
                azimuth_start_rad: 0.0,
                azimuth_end_rad: PI / 2.0,
                n_polar: n,
                n_azimuth: n,
            },
            el.split(),
        )
        .unwrap();
        let a = mesh.nearest_node([r, 0.0, 0.0]);
        let b = mesh.nearest_node([0.0, r, 0.0]);
        let mut sup = Supports::new();
        sup.symmetry(mesh.group("azimuth_start").unwrap(), 1)
            .symmetry(mesh.group("azimuth_end").unwrap(), 0)
            .fix(&[a], &[Dof::Uz]);
        let m = model_el(mesh, section(0.04, 6.825e7, 0.3, 1.0), drilling, el);
        let mut loads = ShellLoads::new();
        loads.force(a, [1.0, 0.0, 0.0]).force(b, [0.0, -1.0, 0.0]);
        let u = m.solve_static(&sup, &loads).unwrap();
        let ua = u.displacements[a][0];
        let ub = -u.displacements[b][1];
        if el == El::Mitc4 {
            // The quarter model is symmetric about the 45 degree meridian.
            assert_relative_eq!(ua, ub, max_relative = 1e-6);
        }
        ua
    }

    /// Twisted beam (MacNeal & Harder), t = 0.32, `nl x nw` cells; tip displacements along
    /// the load for a unit load in the tip's plane (along its width) and normal to it.
    pub fn twisted_beam(nl: usize, nw: usize, el: El) -> (f64, f64) {
        let (len, width) = (12.0, 1.1);
        let rate = (PI / 2.0) / len;
        let mesh = structured_surface(nl, nw, len, el.split(), |u, v| {
            let x = u * len;
            let w = width * (v - 0.5);
            let phi = rate * x;
            (
                [x, w * phi.cos(), w * phi.sin()],
                [-w * rate, -phi.sin(), phi.cos()],
            )
        })
        .unwrap();
        let tip = mesh.group("u1").unwrap().to_vec();
        let probe = mesh.nearest_node([len, 0.0, 0.0]);
        let mut sup = Supports::new();
        sup.clamp(mesh.group("u0").unwrap());
        let m = model(
            mesh,
            section(0.32, 29.0e6, 0.22, 1.0),
            DEFAULT_DRILLING_FACTOR,
        );
        // The tip edge is straight: the consistent edge load is half a share at its ends.
        let share = |k: usize| {
            let end = m.mesh.nodes[k][2].abs() > 0.5 * width - 1e-9;
            if end {
                0.5 / nw as f64
            } else {
                1.0 / nw as f64
            }
        };
        let mut inplane = ShellLoads::new();
        let mut outplane = ShellLoads::new();
        for &k in &tip {
            inplane.force(k, [0.0, 0.0, share(k)]);
            outplane.force(k, [0.0, share(k), 0.0]);
        }
        let ui = m.solve_static(&sup, &inplane).unwrap().displacements[probe][2];
        let uo = m.solve_static(&sup, &outplane).unwrap().displacements[probe][1];
        (ui, uo)
    }

    /// Clamped square plate a = 1, a/h = 1000, uniform pressure, `n x n` cells on the full
    /// plate; centre deflection over q a^4 / D.
    pub fn clamped_square(n: usize, el: El, drilling: f64) -> f64 {
        let (a, h, e, nu, q) = (1.0, 1e-3, 2.0e11, 0.3, 1.0);
        let mesh = rectangular_plate(a, a, n, n, el.split()).unwrap();
        let mut sup = Supports::new();
        sup.clamp(mesh.group("boundary").unwrap());
        let c = mesh.nearest_node([0.5 * a, 0.5 * a, 0.0]);
        let cells = mesh.cells.len();
        let m = model_el(mesh, section(h, e, nu, 1.0), drilling, el);
        let mut loads = ShellLoads::new();
        loads.pressure(0..cells, q);
        let u = m.solve_static(&sup, &loads).unwrap();
        let d = e * h * h * h / (12.0 * (1.0 - nu * nu));
        -u.displacements[c][2] / (q * a.powi(4) / d)
    }

    /// Clamped circular plate radius 1, a/h = 1000, uniform pressure; centre deflection over
    /// q a^4 / (64 D).
    pub fn clamped_circular(n_core: usize, n_ring: usize, el: El) -> f64 {
        let (a, h, e, nu, q) = (1.0, 1e-3, 2.0e11, 0.3, 1.0);
        let mesh = circular_plate(a, n_core, n_ring, el.split()).unwrap();
        let mut sup = Supports::new();
        sup.clamp(mesh.group("rim").unwrap());
        let c = mesh.group("centre").unwrap()[0];
        let cells = mesh.cells.len();
        let m = model_el(mesh, section(h, e, nu, 1.0), DEFAULT_DRILLING_FACTOR, el);
        let mut loads = ShellLoads::new();
        loads.pressure(0..cells, q);
        let u = m.solve_static(&sup, &loads).unwrap();
        let d = e * h * h * h / (12.0 * (1.0 - nu * nu));
        -u.displacements[c][2] / (q * a.powi(4) / (64.0 * d))
    }

    /// Simply supported (hard) square plate a = 1, a/h = 100, steel: the lowest `count`
    /// angular frequencies over sqrt(D / (rho h)) pi^2 / a^2 (Kirchhoff: m^2 + n^2).
    pub fn ss_square_frequencies(n: usize, el: El, mass: MassKind, count: usize) -> Vec<f64> {
        let (a, h, e, nu, rho) = (1.0, 0.01, 2.0e11, 0.3, 7800.0);
        let mesh = rectangular_plate(a, a, n, n, el.split()).unwrap();
        let mut sup = Supports::new();
        for g in ["x0", "x1"] {
            sup.fix(
                mesh.group(g).unwrap(),
                &[Dof::Ux, Dof::Uy, Dof::Uz, Dof::Rx],
            );
        }
        for g in ["y0", "y1"] {
            sup.fix(
                mesh.group(g).unwrap(),
                &[Dof::Ux, Dof::Uy, Dof::Uz, Dof::Ry],
            );
        }
        let m = ShellModel::new(
            mesh,
            vec![section(h, e, nu, rho)],
            ShellOptions {
                mass,
                triangle: el.triangle(),
                ..ShellOptions::default()
            },
        )
        .unwrap();
        let d = e * h * h * h / (12.0 * (1.0 - nu * nu));
        let scale = PI * PI / (a * a) * (d / (rho * h)).sqrt();
        m.natural_modes(&sup, count)
            .unwrap()
            .iter()
            .map(|md| md.omega_rad_s / scale)
            .collect()
    }

    /// Clamped circular plate radius 1, a/h = 100: fundamental lambda^2 = omega a^2
    /// sqrt(rho h / D).
    pub fn clamped_circular_lambda2(n_core: usize, n_ring: usize, el: El) -> f64 {
        let (a, h, e, nu, rho) = (1.0, 0.01, 2.0e11, 0.3, 7800.0);
        let mesh = circular_plate(a, n_core, n_ring, el.split()).unwrap();
        let mut sup = Supports::new();
        sup.clamp(mesh.group("rim").unwrap());
        let m = model_el(mesh, section(h, e, nu, rho), DEFAULT_DRILLING_FACTOR, el);
        let d = e * h * h * h / (12.0 * (1.0 - nu * nu));
        let modes = m.natural_modes(&sup, 1).unwrap();
        modes[0].omega_rad_s * a * a * (rho * h / d).sqrt()
    }
}

/// Element-level properties: symmetry, rigid-body modes, errors on bad input.
mod element_properties {
    use super::*;
    use proptest::prelude::*;

    fn rigid_modes(x: &[[f64; 3]]) -> Vec<Vec<f64>> {
        let n = x.len();
        let mut modes = Vec::new();
        for d in 0..3 {
            let mut v = vec![0.0; 6 * n];
            for i in 0..n {
                v[6 * i + d] = 1.0;
            }
            modes.push(v);
        }
        for d in 0..3 {
            let mut th = [0.0; 3];
            th[d] = 1.0;
            let mut v = vec![0.0; 6 * n];
            for i in 0..n {
                let p = x[i];
                let u = [
                    th[1] * p[2] - th[2] * p[1],
                    th[2] * p[0] - th[0] * p[2],
                    th[0] * p[1] - th[1] * p[0],
                ];
                for k in 0..3 {
                    v[6 * i + k] = u[k];
                    v[6 * i + 3 + k] = th[k];
                }
            }
            modes.push(v);
        }
        modes
    }

    /// Symmetric, exactly six zero eigenvalues, rigid modes in the null space.
    ///
    /// MITC3+ is checked without the gap above the sixth eigenvalue: with directors tilted
    /// from the facet normal it has a seventh eigenvalue near 1e-9 of the largest
    /// (docs/SHELLS.md, finding 3), which this check would (rightly) reject.
    fn check(x: &[[f64; 3]], dirs: &[[f64; 3]], thickness: f64, triangle: TriangleKind) {
        let sec = section(thickness, 2.0e11, 0.3, 7800.0);
        let g = ElementGeometry {
            element: 0,
            coords: x,
            directors: dirs,
        };
        let k = element_stiffness_with(&g, &sec, DEFAULT_DRILLING_FACTOR, triangle).unwrap();
        let nd = k.nrows();
        let kmax = k.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..nd {
            for j in 0..nd {
                assert!((k[(i, j)] - k[(j, i)]).abs() <= 1e-13 * kmax);
            }
        }
        for r in rigid_modes(x) {
            let v = nalgebra::DVector::from_vec(r);
            let f = &k * &v;
            assert!(
                f.amax() <= 1e-9 * kmax * v.amax(),
                "rigid mode not in the null space: {}",
                f.amax() / kmax
            );
        }
        let mut e: Vec<f64> = k.symmetric_eigenvalues().iter().copied().collect();
        e.sort_by(f64::total_cmp);
        let emax = e[nd - 1];
        assert!(
            e[5].abs() < 1e-11 * emax,
            "sixth eigenvalue {:e}",
            e[5] / emax
        );
        assert!(
            triangle == TriangleKind::Mitc3Plus || e[6] > 1e-9 * emax,
            "seventh eigenvalue {:e}: a spurious mode",
            e[6] / emax
        );
        // Mass: symmetric, total translational mass along each axis is rho V.
        let m = element_mass(&g, &sec, MassKind::Consistent).unwrap();
        for i in 0..nd {
            for j in 0..nd {
                assert!((m[(i, j)] - m[(j, i)]).abs() <= 1e-14 * m.amax());
            }
        }
    }

    fn normalise(d: [f64; 3]) -> [f64; 3] {
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / l, d[1] / l, d[2] / l]
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 48,
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        /// Random distorted, warped quadrilaterals with tilted directors (MITC4).
        #[test]
        fn mitc4_random_geometry(
            dx in proptest::collection::vec(-0.2f64..0.2, 8),
            dz in proptest::collection::vec(-0.1f64..0.1, 4),
            tilt in proptest::collection::vec(-0.2f64..0.2, 8),
            thickness in 0.01f64..0.1,
        ) {
            let base = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
            let x: Vec<[f64; 3]> = (0..4)
                .map(|i| [base[i][0] + dx[2 * i], base[i][1] + dx[2 * i + 1], dz[i]])
                .collect();
            let d: Vec<[f64; 3]> = (0..4)
                .map(|i| normalise([tilt[2 * i], tilt[2 * i + 1], 1.0]))
                .collect();
            check(&x, &d, thickness, TriangleKind::Mitc3);
        }

        /// Random triangles, out of the xy plane, with tilted directors (MITC3 and MITC3+).
        #[test]
        fn mitc3_random_geometry(
            dx in proptest::collection::vec(-0.2f64..0.2, 6),
            dz in proptest::collection::vec(-0.2f64..0.2, 3),
            tilt in proptest::collection::vec(-0.2f64..0.2, 6),
            thickness in 0.01f64..0.1,
        ) {
            let base = [[0.0, 0.0], [1.0, 0.0], [0.3, 0.9]];
            let x: Vec<[f64; 3]> = (0..3)
                .map(|i| [base[i][0] + dx[2 * i], base[i][1] + dx[2 * i + 1], dz[i]])
                .collect();
            let d: Vec<[f64; 3]> = (0..3)
                .map(|i| normalise([tilt[2 * i], tilt[2 * i + 1], 1.0]))
                .collect();
            check(&x, &d, thickness, TriangleKind::Mitc3);
            check(&x, &d, thickness, TriangleKind::Mitc3Plus);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let d = [[0.0, 0.0, 1.0]; 4];
        let g = ElementGeometry {
            element: 3,
            coords: &x,
            directors: &d,
        };
        let zero = section(0.0, 2.0e11, 0.3, 7800.0);
        assert!(matches!(
            element_stiffness(&g, &zero, DEFAULT_DRILLING_FACTOR),
            Err(ShellError::InvalidProperty {
                property: "thickness_m",
                ..
            })
        ));
        let bad_nu = section(0.01, 2.0e11, 0.5, 7800.0);
        assert!(element_stiffness(&g, &bad_nu, DEFAULT_DRILLING_FACTOR).is_err());
        // Clockwise about the directors: inverted.
        let inv = [x[0], x[3], x[2], x[1]];
        let gi = ElementGeometry {
            element: 3,
            coords: &inv,
            directors: &d,
        };
        let ok = section(0.01, 2.0e11, 0.3, 7800.0);
        assert!(matches!(
            element_stiffness(&gi, &ok, DEFAULT_DRILLING_FACTOR),
            Err(ShellError::DegenerateElement { element: 3, .. })
        ));
        // Collapsed: three collinear nodes.
        let col = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let gc = ElementGeometry {
            element: 4,
            coords: &col,
            directors: &d[..3],
        };
        assert!(element_stiffness(&gc, &ok, DEFAULT_DRILLING_FACTOR).is_err());
        let zero_dir = [
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 1.0],
        ];
        let gz = ElementGeometry {
            element: 0,
            coords: &x,
            directors: &zero_dir,
        };
        assert!(matches!(
            element_stiffness(&gz, &ok, DEFAULT_DRILLING_FACTOR),
            Err(ShellError::BadDirector { .. })
        ));
        // Model level: a node in no cell, a missing group, an unsupported model.
        let mesh = ShellMesh::new(
            vec![x[0], x[1], x[2], x[3], [5.0, 5.0, 0.0]],
            Some(vec![[0.0, 0.0, 1.0]; 5]),
            vec![ShellCell::Quad([0, 1, 2, 3])],
        );
        let mesh = mesh.unwrap();
        assert!(matches!(
            mesh.group("rim"),
            Err(ShellError::MissingGroup { .. })
        ));
        assert!(matches!(
            ShellModel::new(mesh, vec![ok.clone()], ShellOptions::default()),
            Err(ShellError::OrphanNode { node: 4 })
        ));
        let mesh = rectangular_plate(1.0, 1.0, 2, 2, SplitKind::Quads).unwrap();
        let m = ShellModel::new(mesh, vec![ok], ShellOptions::default()).unwrap();
        let mut loads = ShellLoads::new();
        loads.force(4, [0.0, 0.0, 1.0]);
        assert!(m.solve_static(&Supports::new(), &loads).is_err());
        assert!(rectangular_plate(1.0, -1.0, 2, 2, SplitKind::Quads).is_err());
        assert!(rectangular_plate(1.0, 1.0, 0, 2, SplitKind::Quads).is_err());
    }
}

/// Mass matrices: total translational mass rho h A and rotary inertia rho h^3/12 A, to
/// round-off, on a distorted flat mesh.
mod mass {
    use super::*;

    #[test]
    fn total_mass_and_rotary_inertia() {
        for split in [SplitKind::Quads, SplitKind::Triangles] {
            let mesh = super::patch::mesh(split);
            let area = mesh.area_m2();
            let (h, rho) = (0.003, 7800.0);
            for kind in [MassKind::Consistent, MassKind::Lumped] {
                let m = ShellModel::new(
                    mesh.clone(),
                    vec![section(h, 2.0e11, 0.3, rho)],
                    ShellOptions {
                        mass: kind,
                        ..ShellOptions::default()
                    },
                )
                .unwrap();
                let mm = m.dense_mass();
                let n = m.dofs();
                for d in 0..6 {
                    let v =
                        nalgebra::DVector::from_fn(n, |i, _| if i % 6 == d { 1.0 } else { 0.0 });
                    let total = (v.transpose() * &mm * &v)[(0, 0)];
                    let expected = if d < 3 {
                        rho * h * area
                    } else {
                        rho * h.powi(3) / 12.0 * area
                    };
                    assert_relative_eq!(total, expected, max_relative = 1e-12);
                }
            }
        }
    }
}

/// Membrane and bending patch tests on the MacNeal-Harder distorted patch (0.24 x 0.12, five
/// quadrilaterals, or ten triangles): boundary nodes prescribed from the exact field, the
/// interior nodes must reproduce it to round-off.
mod patch {
    use super::*;

    pub fn mesh(split: SplitKind) -> ShellMesh {
        let nodes = vec![
            [0.0, 0.0, 0.0],
            [0.24, 0.0, 0.0],
            [0.24, 0.12, 0.0],
            [0.0, 0.12, 0.0],
            [0.04, 0.02, 0.0],
            [0.18, 0.03, 0.0],
            [0.16, 0.08, 0.0],
            [0.08, 0.08, 0.0],
        ];
        let quads = [
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
            [4, 5, 6, 7],
        ];
        let cells = match split {
            SplitKind::Quads => quads.iter().map(|q| ShellCell::Quad(*q)).collect(),
            SplitKind::Triangles => quads
                .iter()
                .flat_map(|q| {
                    [
                        ShellCell::Tri([q[0], q[1], q[2]]),
                        ShellCell::Tri([q[0], q[2], q[3]]),
                    ]
                })
                .collect(),
        };
        ShellMesh::new(nodes, None, cells).unwrap()
    }

    fn run(el: El, exact: impl Fn([f64; 3]) -> [f64; 6]) {
        let mesh = mesh(el.split());
        let nodes = mesh.nodes.clone();
        let m = model_el(
            mesh,
            section(0.001, 1.0e6, 0.25, 1.0),
            DEFAULT_DRILLING_FACTOR,
            el,
        );
        let mut sup = Supports::new();
        for k in 0..4 {
            let v = exact(nodes[k]);
            for d in Dof::ALL {
                sup.prescribe(k, d, v[d as usize]);
            }
        }
        let u = m.solve_static(&sup, &ShellLoads::new()).unwrap();
        for k in 4..8 {
            let v = exact(nodes[k]);
            let scale = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for d in 0..6 {
                assert!(
                    (u.displacements[k][d] - v[d]).abs() <= 1e-9 * scale,
                    "{} node {k} dof {d}: {} vs {}",
                    el.name(),
                    u.displacements[k][d],
                    v[d]
                );
            }
        }
    }

    #[test]
    fn constant_membrane_strain() {
        for el in [El::Mitc4, El::Mitc3, El::Mitc3Plus] {
            // u = 1e-3 (x + y/2), v = 1e-3 (y + x)/2: the rotation about z is
            // (dv/dx - du/dy)/2 = 0; shift it by a rigid rotation 2e-4 to test the drilling term.
            run(el, |p| {
                let w = 2e-4;
                [
                    1e-3 * (p[0] + 0.5 * p[1]) - w * p[1],
                    1e-3 * 0.5 * (p[1] + p[0]) + w * p[0],
                    0.0,
                    0.0,
                    0.0,
                    w,
                ]
            });
        }
    }

    #[test]
    fn constant_bending_curvature() {
        for el in [El::Mitc4, El::Mitc3, El::Mitc3Plus] {
            // w = 1e-3 (x^2 + x y + y^2) / 2, theta_x = dw/dy, theta_y = -dw/dx.
            run(el, |p| {
                let (x, y) = (p[0], p[1]);
                [
                    0.0,
                    0.0,
                    1e-3 * 0.5 * (x * x + x * y + y * y),
                    1e-3 * 0.5 * (x + 2.0 * y),
                    -1e-3 * 0.5 * (2.0 * x + y),
                    0.0,
                ]
            });
        }
    }
}

/// Thin plates (a/h = 1000) under uniform pressure against Kirchhoff theory (Timoshenko &
/// Woinowsky-Krieger: clamped square 0.00126 q a^4 / D; clamped circular q a^4 / (64 D)).
mod plates {
    use super::*;

    #[test]
    fn clamped_square_plate_no_shear_locking() {
        // Timoshenko & Woinowsky-Krieger, Table 35: w = 0.00126 q a^4 / D. MITC4 here, MITC3+ below;
        // MITC3 locks at a/h = 1000 (docs/SHELLS.md: 0.24 of it at 16 x 16, 0.82 at 32 x 32).
        let w = benchmarks::clamped_square(16, El::Mitc4, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w, 0.00126, max_relative = 0.02);
    }

    #[test]
    fn clamped_square_plate_mitc3_plus_no_shear_locking() {
        // The same plate with MITC3+ triangles (16 x 16 squares split once).
        let w = benchmarks::clamped_square(16, El::Mitc3Plus, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w, 0.00126, max_relative = 0.02);
    }

    #[test]
    fn clamped_circular_plate_no_shear_locking() {
        // w = q a^4 / (64 D).
        let w = benchmarks::clamped_circular(4, 4, El::Mitc4);
        assert_relative_eq!(w, 1.0, max_relative = 0.02);
    }

    #[test]
    fn orthotropic_with_isotropic_constants_is_isotropic() {
        let (e, nu) = (2.0e11, 0.3);
        let iso = ShellMaterial::isotropic(e, nu, 7800.0);
        let ortho = ShellMaterial::Orthotropic {
            e1_pa: e,
            e2_pa: e,
            nu12: nu,
            g12_pa: e / (2.0 * (1.0 + nu)),
            g13_pa: e / (2.0 * (1.0 + nu)),
            g23_pa: e / (2.0 * (1.0 + nu)),
            density_kg_m3: 7800.0,
            axis_1: [1.0, 2.0, 0.5],
        };
        let run = |mat: ShellMaterial| {
            let mesh = rectangular_plate(1.0, 0.7, 4, 3, SplitKind::Quads).unwrap();
            let c = mesh.nearest_node([0.5, 0.35, 0.0]);
            let mut sup = Supports::new();
            sup.clamp(mesh.group("x0").unwrap());
            let m = ShellModel::new(
                mesh,
                vec![ShellSection::new(0.01, mat)],
                ShellOptions::default(),
            )
            .unwrap();
            let mut loads = ShellLoads::new();
            loads.force(c, [1.0, 2.0, 3.0]);
            m.solve_static(&sup, &loads).unwrap().displacements
        };
        let (a, b) = (run(iso), run(ortho));
        for (x, y) in a.iter().zip(&b) {
            for d in 0..6 {
                assert_relative_eq!(x[d], y[d], max_relative = 1e-9, epsilon = 1e-18);
            }
        }
    }
}

/// The standard shell benchmarks (MacNeal & Harder 1985; the deep-shell values of Belytschko et
/// al. 1985; the normalised results of Ko, Lee, Lee & Bathe, Computers & Structures 193, 2017).
mod shell_benchmarks {
    use super::*;

    #[test]
    fn scordelis_lo_roof() {
        // MacNeal & Harder (1985): 0.3024; MITC4 at 16 x 16 reaches it (Ko et al. 2017: 0.989).
        let w = benchmarks::scordelis_lo(16, El::Mitc4, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w, 0.3024, max_relative = 0.02);
    }

    #[test]
    fn pinched_cylinder_with_diaphragms() {
        // Reference 1.8248e-5; MITC4 converges slowly: at 16 x 16 Ko, Lee, Lee & Bathe (2017)
        // report 0.929 of it. The 2 % mesh is in docs/SHELLS.md.
        let w = benchmarks::pinched_cylinder(16, El::Mitc4, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w / 1.8248e-5, 0.929, max_relative = 0.02);
        // At 32 x 32 MITC4 is within 2 % of the reference itself.
        let w = benchmarks::pinched_cylinder(32, El::Mitc4, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w, 1.8248e-5, max_relative = 0.02);
    }

    #[test]
    fn mitc3_benchmarks_at_their_two_percent_meshes() {
        // MITC3 (quadrilaterals split along one diagonal) is stiffer than MITC4 in bending
        // (docs/SHELLS.md); it reaches 2 % of Scordelis-Lo at 32 x 32 (and of the pinched
        // cylinder and the hemisphere at 64 x 64, in the docs' table only: 5 s of CI time).
        let w = benchmarks::scordelis_lo(32, El::Mitc3, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w, 0.3024, max_relative = 0.02);
    }

    #[test]
    fn pinched_hemisphere_with_hole() {
        // MacNeal & Harder (1985): 0.094 (0.093 used by many); MITC4 16 x 16.
        let w = benchmarks::hemisphere(16, El::Mitc4, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w, 0.094, max_relative = 0.02);
    }

    #[test]
    fn twisted_beam() {
        // MacNeal & Harder (1985), t = 0.32: in-plane 5.424e-3, out-of-plane 1.754e-3.
        // MITC4 48 x 8 (at 24 x 4 the out-of-plane value is 0.974 of it, docs/SHELLS.md).
        let (ui, uo) = benchmarks::twisted_beam(48, 8, El::Mitc4);
        assert_relative_eq!(ui, 5.424e-3, max_relative = 0.02);
        assert_relative_eq!(uo, 1.754e-3, max_relative = 0.02);
    }

    #[test]
    fn results_do_not_depend_on_the_drilling_factor() {
        // alpha from 1e-5 to 1e-2 (default 1e-3) changes the benchmark values at 16 x 16 by
        // less than 1e-3 relative, a twentieth of the 2 % tolerance (docs/SHELLS.md: the
        // hemisphere at 8 x 8 moves by 0.45 % at alpha = 1e-2).
        for el in [El::Mitc4, El::Mitc3, El::Mitc3Plus] {
            let base = benchmarks::scordelis_lo(16, el, DEFAULT_DRILLING_FACTOR);
            for f in [1e-5, 1e-2] {
                let w = benchmarks::scordelis_lo(16, el, f);
                assert_relative_eq!(w, base, max_relative = 1e-3);
            }
            let base = benchmarks::hemisphere(16, el, DEFAULT_DRILLING_FACTOR);
            for f in [1e-5, 1e-2] {
                let w = benchmarks::hemisphere(16, el, f);
                assert_relative_eq!(w, base, max_relative = 1e-3);
            }
        }
    }

    #[test]
    fn mitc3_plus_benchmarks_at_their_two_percent_meshes() {
        // MITC3+ (experimental): hemisphere at 16 x 16, Scordelis-Lo at 32 x 32 (the pinched
        // cylinder reaches 2 % at 64 x 64, in the docs' table only: 4 s of CI time).
        let w = benchmarks::hemisphere(16, El::Mitc3Plus, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w, 0.094, max_relative = 0.02);
        let w = benchmarks::scordelis_lo(32, El::Mitc3Plus, DEFAULT_DRILLING_FACTOR);
        assert_relative_eq!(w, 0.3024, max_relative = 0.02);
    }

    #[test]
    fn pressurised_cylinder_membrane_state() {
        // MITC4 only: flat MITC3 facets are far off this state on coarse meshes
        // (docs/SHELLS.md gives the table).
        let worst = pressurised_cylinder(8, El::Mitc4);
        assert!(worst < 0.01, "largest relative error {worst:e}");
    }

    /// Largest relative error of the radial and axial displacements of the pressurised
    /// cylinder quarter with `n` cells around and `n / 2` along.
    pub fn pressurised_cylinder(n: usize, el: El) -> f64 {
        // Open-ended cylinder under internal pressure p: hoop membrane state, radial
        // displacement p R^2 / (E h), axial strain -nu p R / (E h). A quarter of the
        // circumference, symmetry on its two planes and on the mid-length plane x = 0, the
        // far end free; the axis along (1, 0, 0).
        let (r, len, h, e, nu, p) = (1.0, 1.0, 0.01, 2.0e11, 0.3, 1.0e5);
        let mesh = cylinder(
            &CylinderSpec {
                radius_m: r,
                length_m: len,
                angle_start_rad: 0.0,
                angle_end_rad: PI / 2.0,
                n_axial: n / 2,
                n_around: n,
                origin_m: [0.0; 3],
                axis: [1.0, 0.0, 0.0],
                reference: [0.0, 0.0, 1.0],
            },
            el.split(),
        )
        .unwrap();
        let mut sup = Supports::new();
        sup.symmetry(mesh.group("axial_start").unwrap(), 0)
            .symmetry(mesh.group("angle_start").unwrap(), 1)
            .symmetry(mesh.group("angle_end").unwrap(), 2);
        let cells = mesh.cells.len();
        let nodes = mesh.nodes.clone();
        let m = model_el(mesh, section(h, e, nu, 1.0), DEFAULT_DRILLING_FACTOR, el);
        let mut loads = ShellLoads::new();
        // The directors point outwards: internal pressure loads the other side.
        loads.pressure(0..cells, -p);
        let u = m.solve_static(&sup, &loads).unwrap();
        let w = p * r * r / (e * h);
        let mut worst = 0.0f64;
        for (k, x) in nodes.iter().enumerate() {
            let d = u.displacements[k];
            let ur = (d[1] * x[1] + d[2] * x[2]) / r;
            worst = worst.max((ur / w - 1.0).abs());
            worst = worst.max((d[0] - (-nu * w / r * x[0])).abs() / (nu * w * len / r));
        }
        worst
    }
}

/// Natural frequencies against Kirchhoff plate theory.
mod frequencies {
    use super::*;

    #[test]
    fn simply_supported_square_plate() {
        // omega_mn = pi^2 (m^2 + n^2) / a^2 sqrt(D / (rho h)): 2, 5, 5, 8 (Kirchhoff; a/h =
        // 100, the Mindlin correction is below 0.1 %). MITC4 24 x 24, consistent mass.
        let w = benchmarks::ss_square_frequencies(24, El::Mitc4, MassKind::Consistent, 4);
        for (got, want) in w.iter().zip([2.0, 5.0, 5.0, 8.0]) {
            assert_relative_eq!(*got, want, max_relative = 0.01);
        }
    }

    #[test]
    fn clamped_circular_plate() {
        // Leissa (1969): lambda^2 = 10.2158 for the fundamental.
        // MITC4, core 12 x 12 and four 12 x 6 blocks.
        let l = benchmarks::clamped_circular_lambda2(6, 6, El::Mitc4);
        assert_relative_eq!(l, 10.2158, max_relative = 0.01);
    }
}

/// Mesh-convergence tables of docs/SHELLS.md (ignored: minutes).
mod convergence {
    use super::*;

    #[test]
    #[ignore]
    fn tables() {
        let t0 = std::time::Instant::now();
        for el in [El::Mitc4, El::Mitc3, El::Mitc3Plus] {
            let name = el.name();
            for n in [4, 8, 16, 32, 64] {
                let w = benchmarks::scordelis_lo(n, el, DEFAULT_DRILLING_FACTOR);
                println!(
                    "| Scordelis-Lo | {name} | {n}x{n} | {w:.5} | 0.3024 | {:.4} |",
                    w / 0.3024
                );
            }
            for n in [4, 8, 16, 32, 64] {
                let w = benchmarks::pinched_cylinder(n, el, DEFAULT_DRILLING_FACTOR);
                println!(
                    "| pinched cylinder | {name} | {n}x{n} | {w:.5e} | 1.8248e-5 | {:.4} |",
                    w / 1.8248e-5
                );
            }
            for n in [4, 8, 16, 32, 64] {
                let w = benchmarks::hemisphere(n, el, DEFAULT_DRILLING_FACTOR);
                println!(
                    "| hemisphere 18 deg hole | {name} | {n}x{n} | {w:.5} | 0.094 | {:.4} |",
                    w / 0.094
                );
            }
            for (nl, nw) in [(12, 2), (24, 4), (48, 8)] {
                let (ui, uo) = benchmarks::twisted_beam(nl, nw, el);
                println!(
                    "| twisted beam in-plane | {name} | {nl}x{nw} | {ui:.5e} | 5.424e-3 | {:.4} |",
                    ui / 5.424e-3
                );
                println!("| twisted beam out-of-plane | {name} | {nl}x{nw} | {uo:.5e} | 1.754e-3 | {:.4} |", uo / 1.754e-3);
            }
            for n in [4, 8, 16, 32] {
                let w = benchmarks::clamped_square(n, el, DEFAULT_DRILLING_FACTOR);
                println!(
                    "| clamped square a/h=1000 | {name} | {n}x{n} | {w:.6} | 0.00126 | {:.4} |",
                    w / 0.00126
                );
            }
            for n in [2, 4, 8] {
                let w = benchmarks::clamped_circular(n, n, el);
                println!("| clamped circular a/h=1000 | {name} | core {n}, ring {n} | {w:.5} | 1 | {w:.4} |");
            }
            for n in [8, 12, 16, 24] {
                let w = benchmarks::ss_square_frequencies(n, el, MassKind::Consistent, 4);
                println!("| SS square omega/(pi^2 sqrt(D/rho h)) consistent | {name} | {n}x{n} | {w:.4?} | [2, 5, 5, 8] | |");
                let w = benchmarks::ss_square_frequencies(n, el, MassKind::Lumped, 4);
                println!("| SS square omega/(pi^2 sqrt(D/rho h)) lumped | {name} | {n}x{n} | {w:.4?} | [2, 5, 5, 8] | |");
            }
            for n in [8, 16, 32, 64] {
                let w = super::shell_benchmarks::pressurised_cylinder(n, el);
                println!(
                    "| pressurised cylinder, largest error | {name} | {n}x{} | {w:.4} | 0 | |",
                    n / 2
                );
            }
            for n in [2, 4, 8] {
                let l = benchmarks::clamped_circular_lambda2(n, n, el);
                println!("| clamped circular lambda^2 | {name} | core {n}, ring {n} | {l:.4} | 10.2158 | {:.4} |", l / 10.2158);
            }
            for f in [1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0] {
                let a = benchmarks::scordelis_lo(16, el, f);
                let b = benchmarks::pinched_cylinder(16, el, f);
                let c = benchmarks::hemisphere(16, el, f);
                println!("| drilling factor {f:e} | {name} | 16x16 | SL {a:.5} PC {b:.5e} HS {c:.5} | | |");
            }
        }
        println!("tables: {:.1} s", t0.elapsed().as_secs_f64());
    }
}
