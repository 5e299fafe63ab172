use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    kirchhoff::cli::main(kirchhoff::cli::Cli::parse())
}
