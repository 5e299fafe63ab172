use std::process::ExitCode;

use clap::Parser;

/// mimalloc for the command-line tool (see Cargo.toml); the library crates leave the choice to
/// their users.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    kirchhoff::cli::main(kirchhoff::cli::Cli::parse())
}
