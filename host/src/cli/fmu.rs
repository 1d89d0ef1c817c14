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
    /// `<DefaultExperiment stopTime>`: the simulated time importers run to by default.
    #[arg(long, value_name = "T")]
    stop_time: Option<f64>,
    /// `<DefaultExperiment stepSize>`: the communication step importers use by default.
    #[arg(long, value_name = "H")]
    step: Option<f64>,
    /// Leave out `generationDateAndTime`, so the same export gives the same bytes.
    #[arg(long)]
    no_generation_date: bool,
    /// The adapter library built for another platform (or, for x86_64-linux,
    /// one to pack instead of this machine's), e.g. `x86_64-windows=physrc_fmu.dll`.
    #[arg(long = "add-binary", value_name = "PLATFORM=FILE")]
    add_binary: Vec<String>,
    /// The component's plugin library built for that platform, e.g. `x86_64-windows=arm.dll`.
    #[arg(long = "add-plugin", value_name = "PLATFORM=FILE")]
    add_plugin: Vec<String>,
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
    for (name, value) in [("--stop-time", args.stop_time), ("--step", args.step)] {
        if let Some(x) = value {
            if !(x.is_finite() && x > 0.0) {
                bail!("{name} {x}: must be a finite number > 0");
            }
        }
    }
    let added = |option: &str, list: &[String]| -> anyhow::Result<Vec<package::AddedBinary>> {
        list.iter()
            .map(|t| package::parse_added(option, t).map_err(|e| anyhow!(e)))
            .collect()
    };
    let options = package::Options {
        v3,
        extras: crate::fmi::describe::Extras {
            generated: if args.no_generation_date {
                None
            } else {
                Some(package::generation_time().map_err(|e| anyhow!(e))?)
            },
            stop_time: args.stop_time,
            step: args.step,
        },
        binaries: added("--add-binary", &args.add_binary)?,
        plugins: added("--add-plugin", &args.add_plugin)?,
    };
    let search = SearchPath::standard(None);
    let component = crate::catalog::resolve(&search, &args.component)?;
    let adapter = package::find_adapter(&search).map_err(|e| anyhow!(e))?;
    let notes = package::export(&component, &args.sets, &options, &adapter, &args.output)
        .map_err(|e| anyhow!(e))?;
    crate::say!(
        "wrote {} (FMI {}.0 co-simulation, component '{}')",
        args.output.display(),
        args.fmi_version,
        component.id()
    );
    for note in notes {
        crate::say!("note: {note}");
    }
    Ok(ExitCode::SUCCESS)
}
