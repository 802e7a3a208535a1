//! `struct-fe`: the structure process of bubblefsi. A thin layer over the `struct_fe` library:
//! `--protocol-version` (for scripts probing the binary) and `modes MESH` (natural frequencies
//! of a Gmsh mesh). The protocol server wraps `struct_fe::StructureSolver` (see `protocol`).

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use struct_fe::{Formulation, MassMatrix, Material, Model, ModelSpec, Support};

#[derive(Parser)]
#[command(
    name = "struct-fe",
    version,
    about = "Structure process of bubblefsi (axisymmetric finite elements)"
)]
struct Args {
    /// Print the protocol version and exit.
    #[arg(long)]
    protocol_version: bool,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Natural frequencies of an axisymmetric Gmsh mesh (x = r, y = z), one material.
    Modes {
        /// Gmsh MSH 4.1 or 2.2 ASCII file.
        mesh: PathBuf,
        /// Number of modes to print.
        #[arg(long, default_value_t = 6)]
        count: usize,
        #[arg(long, default_value_t = 200e9)]
        youngs_modulus_pa: f64,
        #[arg(long, default_value_t = 0.3)]
        poisson_ratio: f64,
        #[arg(long, default_value_t = 7850.0)]
        density_kg_m3: f64,
        /// Physical group whose nodes are clamped (repeatable).
        #[arg(long)]
        clamp: Vec<String>,
        /// Physical group whose nodes have u_z = 0 (repeatable).
        #[arg(long)]
        fix_z: Vec<String>,
        /// Physical group moving as one rigid body (repeatable).
        #[arg(long)]
        rigid: Vec<String>,
        /// incompatible_modes, mean_dilatation or plain.
        #[arg(long, default_value = "incompatible_modes")]
        formulation: String,
        /// Row-sum lumped mass instead of the consistent mass.
        #[arg(long)]
        lumped_mass: bool,
    },
}

fn main() -> ExitCode {
    let args = Args::parse();
    if args.protocol_version {
        println!("{}", protocol::PROTOCOL_VERSION);
        return ExitCode::SUCCESS;
    }
    match args.command {
        Some(cmd) => match run(cmd) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e:#}");
                ExitCode::from(2)
            }
        },
        None => {
            eprintln!("error: no command given (try `struct-fe modes MESH` or `--protocol-version`); the coupling server is started by the protocol crate");
            ExitCode::from(2)
        }
    }
}

fn run(cmd: Command) -> anyhow::Result<()> {
    let Command::Modes {
        mesh,
        count,
        youngs_modulus_pa,
        poisson_ratio,
        density_kg_m3,
        clamp,
        fix_z,
        rigid,
        formulation,
        lumped_mass,
    } = cmd;
    let formulation = match formulation.as_str() {
        "incompatible_modes" => Formulation::IncompatibleModes,
        "mean_dilatation" => Formulation::MeanDilatation,
        "plain" => Formulation::Plain,
        other => anyhow::bail!(
            "--formulation {other}: expected incompatible_modes, mean_dilatation or plain"
        ),
    };
    let mesh = struct_fe::io::gmsh::read(&mesh)?;
    let material = Material::isotropic("material", youngs_modulus_pa, poisson_ratio, density_kg_m3);
    let mut spec = ModelSpec::new(mesh, vec![material]);
    spec.formulation = formulation;
    spec.mass_matrix = if lumped_mass {
        MassMatrix::Lumped
    } else {
        MassMatrix::Consistent
    };
    spec.supports = clamp
        .iter()
        .map(|g| Support::clamp(g))
        .chain(fix_z.iter().map(|g| Support::axial(g)))
        .collect();
    spec.rigid_regions = rigid;
    let model = Model::new(spec)?;
    let modes = struct_fe::natural_modes(&model, count)?;
    println!(
        "# {} free DOFs; mode, omega (rad/s), frequency (Hz)",
        model.equations()
    );
    for (i, m) in modes.iter().enumerate() {
        println!("{} {:.6e} {:.6e}", i + 1, m.omega_rad_s, m.frequency_hz);
    }
    Ok(())
}
