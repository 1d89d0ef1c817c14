//! The `physrc` command line.

use std::process::ExitCode;

fn main() -> ExitCode {
    physrc::cli::main()
}
