//! `struct-fe`: the structure process of bubblefsi. A thin layer over the `struct_fe` library:
//! `serve CONFIG.toml --prefix P --service S` (the coupling server, `docs/STRUCTURE.md`),
//! `--protocol-version` (for scripts probing the binary) and `modes MESH` (natural frequencies
//! of a Gmsh mesh).
//!
//! Exit status: 0 after a clean shutdown (or a successful command), 2 for bad input (command
//! line, structure file, mesh), 1 when serving fails (the fluid died, left, timed out, or
//! refused the handshake). Errors are one line on stderr.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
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
    /// Serve a structure (rigid body or finite elements) to the fluid over iceoryx2 until the
    /// fluid shuts the session down.
    Serve {
        /// Structure file (TOML, SI; docs/STRUCTURE.md).
        config: PathBuf,
        /// iceoryx2 domain prefix of the run (the fluid's `IpcConfig::prefix`).
        #[arg(long)]
        prefix: String,
        /// Base of the run's service names (the fluid's `IpcConfig::service_base`).
        #[arg(long)]
        service: String,
        /// Longest wait for the fluid's next request, s (default: no limit; a dead fluid is
        /// detected anyway).
        #[arg(long)]
        step_timeout_s: Option<f64>,
        /// Longest wait for the fluid to connect and say hello, s.
        #[arg(long, default_value_t = 60.0)]
        connect_timeout_s: f64,
        /// iceoryx2 root folder (default /tmp/iceoryx2/).
        #[arg(long)]
        root: Option<PathBuf>,
        /// Wait slice, ms (20-100: liveness and missed wake-ups are re-checked after each).
        #[arg(long, default_value_t = 50)]
        slice_ms: u64,
    },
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
        Some(Command::Serve {
            config,
            prefix,
            service,
            step_timeout_s,
            connect_timeout_s,
            root,
            slice_ms,
        }) => serve(
            &config,
            &prefix,
            &service,
            step_timeout_s,
            connect_timeout_s,
            root,
            slice_ms,
        ),
        Some(cmd) => match run(cmd) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e:#}");
                ExitCode::from(2)
            }
        },
        None => {
            eprintln!("error: no command given (try `struct-fe serve CONFIG.toml --prefix P --service S`, `struct-fe modes MESH` or `--protocol-version`)");
            ExitCode::from(2)
        }
    }
}

fn seconds(name: &str, s: f64) -> Result<Duration, String> {
    if s.is_finite() && s > 0.0 {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(format!(
            "--{name} {s}: must be a positive number of seconds"
        ))
    }
}

fn serve(
    config: &std::path::Path,
    prefix: &str,
    service: &str,
    step_timeout_s: Option<f64>,
    connect_timeout_s: f64,
    root: Option<PathBuf>,
    slice_ms: u64,
) -> ExitCode {
    let bad = |m: String| {
        eprintln!("error: {m}");
        ExitCode::from(2)
    };
    let mut cfg = protocol::IpcConfig::new(prefix, service);
    match step_timeout_s
        .map(|s| seconds("step-timeout-s", s))
        .transpose()
    {
        Ok(t) => cfg.idle_timeout = t,
        Err(m) => return bad(m),
    }
    match seconds("connect-timeout-s", connect_timeout_s) {
        Ok(t) => cfg.connect_timeout = t,
        Err(m) => return bad(m),
    }
    if !(20..=1000).contains(&slice_ms) {
        return bad(format!("--slice-ms {slice_ms}: expected 20 to 1000"));
    }
    cfg.slice = Duration::from_millis(slice_ms);
    cfg.root_path = root;
    let structure = match struct_fe::config::load_served(config) {
        Ok(s) => s,
        Err(e) => return bad(e.to_string()),
    };
    eprintln!(
        "struct-fe: serving {} on '{}' in domain '{}'",
        structure.describe(),
        service,
        prefix
    );
    let result = match structure {
        struct_fe::config::Served::Structure(struct_fe::config::Structure::Rigid(s)) => {
            cfg.initial_max_values = 3 * 2 * protocol_nodes(&s);
            protocol::serve(&cfg, s)
        }
        struct_fe::config::Served::Structure(struct_fe::config::Structure::Fe(s)) => {
            cfg.initial_max_values = 3 * 2 * protocol_nodes(&s);
            protocol::serve(&cfg, s)
        }
        struct_fe::config::Served::Shell(s) => {
            cfg.initial_max_values = 3 * 3 * protocol_nodes(&s);
            protocol::serve(&cfg, s)
        }
    };
    match result {
        Ok(summary) => {
            eprintln!("struct-fe: served {} steps, clean shutdown", summary.steps);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {}", e.to_string().replace('\n', " "));
            ExitCode::from(1)
        }
    }
}

/// Wetted nodes times values per node (reply slices are sized from it).
fn protocol_nodes<S: protocol::StructureSolver>(s: &S) -> usize {
    let w = s.wetted_surface();
    (w.node_count() * w.geometry.dimension()).div_ceil(2).max(1)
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
    } = cmd
    else {
        unreachable!("serve is handled by main");
    };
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
