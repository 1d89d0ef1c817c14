//! `physrc fmu export`: package a component as an FMI 3.0 or 2.0
//! co-simulation FMU (see docs/fmi.md).

use super::CliResult;
use crate::fmi::package;
use crate::plugin::SearchPath;
use anyhow::{anyhow, bail};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: FmuCommand,
}

#[derive(clap::Subcommand)]
enum FmuCommand {
    /// Package a component (by id or library path) as a co-simulation FMU.
    Export(ExportArgs),
}

#[derive(clap::Args)]
struct ExportArgs {
    /// Component id (e.g. `cc-arm`) or path to a plugin library.
    component: String,
    /// Start value of a parameter or input in the FMU: NAME=VALUE, NAME[i]=VALUE.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    sets: Vec<String>,
    /// FMI version of the FMU: 3 or 2.
    #[arg(long, default_value_t = 3, value_name = "3|2")]
    fmi_version: u32,
    /// The FMU file to write.
    #[arg(short, long, value_name = "FILE.fmu")]
    output: PathBuf,
}

pub fn run(args: Args) -> CliResult {
    match args.command {
        FmuCommand::Export(a) => export(a),
    }
}

fn export(args: ExportArgs) -> CliResult {
    let v3 = match args.fmi_version {
        3 => true,
        2 => false,
        other => bail!("--fmi-version: {other} is not supported (3 or 2)"),
    };
    let search = SearchPath::standard(None);
    let component = search.resolve(&args.component)?;
    let adapter = package::find_adapter(&search).map_err(|e| anyhow!(e))?;
    package::export(&component, &args.sets, v3, &adapter, &args.output).map_err(|e| anyhow!(e))?;
    crate::say!(
        "wrote {} (FMI {}.0 co-simulation, component '{}')",
        args.output.display(),
        args.fmi_version,
        component.id()
    );
    Ok(ExitCode::SUCCESS)
}
