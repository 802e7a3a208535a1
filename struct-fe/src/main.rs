//! `struct-fe`: the structure process of bubblefsi. The finite-element solver and the
//! protocol server land with the coupling issues; until then this binary only reports the
//! protocol version it speaks, so that scripts can probe for it.

use clap::Parser;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "struct-fe",
    version,
    about = "Structure process of bubblefsi (finite elements, rigid bodies)"
)]
struct Args {
    /// Print the protocol version and exit.
    #[arg(long)]
    protocol_version: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    if args.protocol_version {
        println!("{}", protocol::PROTOCOL_VERSION);
        return ExitCode::SUCCESS;
    }
    eprintln!("error: struct-fe cannot serve a structure yet: the coupling protocol is not implemented in this version (run cases with fixed or prescribed bodies through `bubblefsi run`)");
    ExitCode::from(2)
}
