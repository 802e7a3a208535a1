//! The seed paper's flexible sphere (`cases/sphere-1.5-flexible.toml`) in the water: its
//! axisymmetric natural modes, dry and wet, against thin-shell theory, and where they lie
//! against the bubble's period as the sphere's mass changes (they decide the order of the
//! moving and the flexible sphere's periods; cases/README.md, "The spheres against the seed
//! paper").
//!
//! Wet modes: the BEM's added-mass operator on the shell's wetted nodes (the operator the
//! coupled runs hand the structure) in struct-fe's mass matrix, as tests/tests/validation/wetted_plate.rs
//! does for the baffled plate. The bubble of the case is moved 50 sphere radii away (and
//! gravity switched off, which the operator does not see) so that the liquid is the sphere's
//! alone: a pressure-release sphere of R0 = 0.177 m at distance d changes the shell's added
//! mass by about R0 a / d^2 (5 % where the case has it, 4e-5 there).
//!
//! Theory (incompressible liquid): Hayek (1966, J. Acoust. Soc. Am. 40, 342-348; the
//! approximation of Wilkinson's theory that Code_Aster's validation case SDLS07 uses) for the
//! thin shell in vacuum, Omega = omega a / c_p, c_p^2 = E / (rho_s (1 - nu^2)), b = n (n + 1),
//! beta^2 = h^2 / (12 a^2):
//!   Omega^4 - Omega^2 [1 + 3 nu - beta^2 (1 - nu) + b (1 + beta^2 nu + beta^2 b)]
//!     + beta^2 b (b^2 - 4 b + 5 - nu^2) + (1 - nu^2) (b - 2 (1 + beta^2)) = 0,
//! whose tangential diagonal is (1 + beta^2) (b - 1 + nu) (Junger & Feit, Sound, Structures
//! and Their Interaction, section 7); the liquid adds rho_f a / (n + 1) per unit area to the
//! radial motion of mode n (docs/REFERENCES.md s. 6).

use bubblefsi_tests::{case_text, wetted_added_mass_operator};
use coordinator::case::{resolve_str, ShellMass, StructureKind};
use coordinator::io::modes::{
    add_liquid_mass, bubble_period_s, dominant_order, fe_model, wetted_displacements,
};
use std::f64::consts::PI;
use struct_fe::{natural_modes, Model};

const CASE: &str = "sphere-1.5-flexible.toml";
/// The case's shell mass (kg): 225 times the water the bubble displaces at R_max.
const PAPER_MASS_KG: f64 = 82251.0;
/// The Legendre orders compared (n = 1 is the rigid translation, at zero frequency).
const ORDERS: [usize; 4] = [0, 2, 3, 4];

/// The case with its bubble 50 sphere radii above the sphere, no gravity and the shell mass
/// `mass_kg`.
fn isolated_sphere_case(mass_kg: f64) -> String {
    let text = case_text(CASE);
    let replace = |text: String, from: &str, to: &str| {
        assert!(text.contains(from), "{CASE}: no '{from}'");
        text.replacen(from, to, 1)
    };
    let text = replace(
        text,
        "center_m = [0.0, 0.0, 2.439647]",
        "center_m = [0.0, 0.0, 88.71445]",
    );
    let text = replace(text, "gravity_m_s2 = 9.81", "gravity_m_s2 = 0.0");
    replace(
        text,
        "mass_kg = 82251.0 ",
        &format!("mass_kg = {mass_kg:e} "),
    )
}

/// The lowest mode of one Legendre order.
#[derive(Clone, Copy, Debug)]
struct OrderMode {
    omega_rad_s: f64,
    /// The order's share in the mode's radial displacement.
    share: f64,
}

/// Per order of `ORDERS`, the lowest mode whose radial displacement is mostly that order.
fn lowest_modes_by_order(model: &Model) -> Vec<OrderMode> {
    let modes = natural_modes(model, model.equations()).unwrap();
    let mut found = vec![None; ORDERS.len()];
    for m in &modes {
        // the case's sphere is centred at the origin
        let (order, share) = dominant_order(model, &wetted_displacements(model, &m.shape), 0.0);
        if let Some(k) = ORDERS.iter().position(|&n| n == order) {
            found[k].get_or_insert(OrderMode {
                omega_rad_s: m.omega_rad_s,
                share,
            });
        }
    }
    found
        .into_iter()
        .zip(ORDERS)
        .map(|(f, n)| f.unwrap_or_else(|| panic!("no mode of order {n}")))
        .collect()
}

/// The shell of the case, as thin-shell theory sees it.
struct Shell {
    /// Mid-surface radius (m).
    a: f64,
    /// Outer (wetted) radius (m).
    outer: f64,
    h: f64,
    e: f64,
    nu: f64,
    /// Mass per unit mid-surface area (kg/m^2).
    mass_per_area: f64,
    rho_f: f64,
}

impl Shell {
    fn of_case(text: &str) -> Shell {
        let resolved = resolve_str(text).unwrap();
        let StructureKind::FeSphere(fe) = &resolved.structures[0].kind else {
            panic!("{CASE}: not an FE sphere")
        };
        let ShellMass::TotalKg(mass) = fe.shell else {
            panic!("{CASE}: the shell's mass is given as a total")
        };
        let a = fe.radius_m - fe.thickness_m / 2.0;
        Shell {
            a,
            outer: fe.radius_m,
            h: fe.thickness_m,
            e: fe.youngs_modulus_pa,
            nu: fe.poisson_ratio,
            mass_per_area: mass / (4.0 * PI * a * a),
            rho_f: resolved.scales.density_kg_m3,
        }
    }

    /// Lowest omega (rad/s) of the axisymmetric modes of order n, wet or dry.
    fn omega(&self, n: usize, wet: bool) -> f64 {
        let nu = self.nu;
        // the liquid's mass on the outer surface, per unit mid-surface area
        let mu = if wet {
            self.rho_f * self.outer / (n as f64 + 1.0) * (self.outer / self.a).powi(2)
                / self.mass_per_area
        } else {
            0.0
        };
        let omega2 = if n == 0 {
            2.0 * (1.0 + nu) / (1.0 + mu)
        } else {
            let b = (n * (n + 1)) as f64;
            let beta2 = self.h * self.h / (12.0 * self.a * self.a);
            let trace = 1.0 + 3.0 * nu - beta2 * (1.0 - nu) + b * (1.0 + beta2 * nu + beta2 * b);
            let det = beta2 * b * (b * b - 4.0 * b + 5.0 - nu * nu)
                + (1.0 - nu * nu) * (b - 2.0 * (1.0 + beta2));
            let tangential = (1.0 + beta2) * (b - 1.0 + nu);
            // (tangential - W)(trace - tangential - (1 + mu) W) - coupling^2 = 0, W = Omega^2
            let p = tangential * (1.0 + mu) + trace - tangential;
            (p - (p * p - 4.0 * (1.0 + mu) * det).sqrt()) / (2.0 * (1.0 + mu))
        };
        let rho_s = self.mass_per_area / self.h;
        let c_p = (self.e / (rho_s * (1.0 - nu * nu))).sqrt();
        omega2.sqrt() * c_p / self.a
    }
}

/// The FE shell's modes per order of `ORDERS`, dry and with the liquid's added mass.
struct ShellModes {
    dry: Vec<OrderMode>,
    wet: Vec<OrderMode>,
    /// The added-mass operator's largest relative asymmetry.
    asymmetry: f64,
}

/// The modes of the case's shell of mass `mass_kg` with the liquid's operator `operator`.
fn fe_modes(mass_kg: f64, operator: &[f64]) -> ShellModes {
    let resolved = resolve_str(&isolated_sphere_case(mass_kg)).unwrap();
    let mut model = fe_model(&resolved.structures[0]).unwrap();
    let dry = lowest_modes_by_order(&model);
    let asymmetry = add_liquid_mass(&mut model, operator).unwrap();
    ShellModes {
        dry,
        wet: lowest_modes_by_order(&model),
        asymmetry,
    }
}

#[test]
fn flexible_sphere_modes_dry_and_wet_match_thin_shell_theory() {
    // Tolerances: dry 1 % (thin-shell theory against a 64 x 1 continuum mesh at
    // h / a = 0.019: its breathing mode is within 4e-5 of exact elasticity, the consistent
    // mass's faceting costs about 2e-4 at 64 segments); wet 2 % (the thin shell does not say
    // whether the liquid's radius is the wetted or the mid-surface one: (a_outer / a)^3 is
    // 1.029, 1.4 % in frequency when the liquid's mass dominates).
    let text = isolated_sphere_case(PAPER_MASS_KG);
    let shell = Shell::of_case(&text);
    let operator = wetted_added_mass_operator(&text, 0);
    let ShellModes {
        dry,
        wet,
        asymmetry,
    } = fe_modes(PAPER_MASS_KG, &operator);
    println!("added-mass operator asymmetry {asymmetry:.2e}");
    for (k, &n) in ORDERS.iter().enumerate() {
        let (theory_dry, theory_wet) = (shell.omega(n, false), shell.omega(n, true));
        println!(
            "n = {n}: dry FE {:.2} Hz (radial share {:.4}), theory {:.2} Hz ({:+.3} %); wet FE {:.2} Hz (share {:.4}), theory {:.2} Hz ({:+.3} %)",
            dry[k].omega_rad_s / (2.0 * PI),
            dry[k].share,
            theory_dry / (2.0 * PI),
            100.0 * (dry[k].omega_rad_s / theory_dry - 1.0),
            wet[k].omega_rad_s / (2.0 * PI),
            wet[k].share,
            theory_wet / (2.0 * PI),
            100.0 * (wet[k].omega_rad_s / theory_wet - 1.0),
        );
        assert!(
            dry[k].share > 0.95 && wet[k].share > 0.95,
            "order {n}: not a pure mode"
        );
        assert!(
            (dry[k].omega_rad_s / theory_dry - 1.0).abs() < 0.01,
            "order {n} dry: FE {} rad/s, theory {theory_dry}",
            dry[k].omega_rad_s
        );
        assert!(
            (wet[k].omega_rad_s / theory_wet - 1.0).abs() < 0.02,
            "order {n} wet: FE {} rad/s, theory {theory_wet}",
            wet[k].omega_rad_s
        );
    }
}

#[test]
fn flexible_sphere_wet_modes_straddle_the_bubble_period_at_the_papers_mass() {
    // The bubble's time scale: its free-field Rayleigh-Plesset period (first volume minimum)
    // with the case's gas; next to the fixed sphere the period is 35.00 ms (cases/README.md).
    let bubble_period_s =
        bubble_period_s(&resolve_str(&case_text(CASE)).unwrap()).expect("a volume minimum");
    let operator = wetted_added_mass_operator(&isolated_sphere_case(PAPER_MASS_KG), 0);
    // the ratios of cases/sphere-mass-sweep.sh: mass over the water the bubble displaces at
    // R_max (225 is the paper's)
    let ratios = [225.0, 169.0, 112.0, 56.0, 28.0];
    println!(
        "bubble period (Rayleigh-Plesset) {:.2} ms; wet periods (ms) of the orders {ORDERS:?}:",
        1e3 * bubble_period_s
    );
    let mut shell_periods = Vec::new();
    for ratio in ratios {
        let wet = fe_modes(PAPER_MASS_KG * ratio / 225.0, &operator).wet;
        let periods: Vec<f64> = wet.iter().map(|m| 2.0 * PI / m.omega_rad_s).collect();
        println!(
            "| {ratio} | {} |",
            periods
                .iter()
                .map(|p| format!("{:.1}", 1e3 * p))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        // the shell's own modes: orders 2, 3, 4 (the breathing mode is the fastest)
        let shell = &periods[1..];
        shell_periods.push((
            shell.iter().copied().fold(f64::MAX, f64::min),
            shell.iter().copied().fold(f64::MIN, f64::max),
        ));
    }
    // at the paper's mass and a quarter lighter the bubble's period lies among the shell's
    // wet periods of orders 2-4 (a resonant shell); from half the mass down all of them are
    // shorter (a shell that follows the bubble's pressure), where the mass sweep's flexible
    // sphere has the paper's order of periods by a wide margin
    for (k, &(shortest, longest)) in shell_periods.iter().enumerate().take(2) {
        assert!(
            shortest < bubble_period_s && bubble_period_s < longest,
            "mass ratio {}: wet periods {shortest}-{longest} s, bubble {bubble_period_s} s",
            ratios[k]
        );
    }
    for (k, &(_, longest)) in shell_periods.iter().enumerate().skip(3) {
        assert!(
            longest < bubble_period_s,
            "mass ratio {}: longest wet period {longest} s, bubble {bubble_period_s} s",
            ratios[k]
        );
    }
}
