//! Port of SUNDIALS' `idaRoberts_dns.c` (Robertson kinetics, dense solver,
//! user Jacobian, two root functions) through the safe wrapper. Prints the
//! same table and final statistics as the C program.
//!
//! `cargo run --release -p sundials-wrapper --example roberts_dns [-- --csv FILE]`
//! (`--csv` writes the CSV statistics the C program writes to
//! `idaRoberts_dns_stats.csv`).

#[allow(dead_code)]
#[path = "../shared/roberts.rs"]
mod roberts;

use std::process::ExitCode;

use sundials_wrapper::StatsFormat;

fn main() -> Result<ExitCode, Box<dyn std::error::Error>> {
    let csv_path = {
        let args: Vec<String> = std::env::args().collect();
        args.iter().position(|a| a == "--csv").and_then(|i| args.get(i + 1).cloned())
    };

    print!("{}", roberts::header("dns"));
    let mut ida = roberts::build(roberts::Solver::Dense)?;
    let rows = roberts::run(&mut ida)?;
    for r in &rows {
        print!("{}", roberts::format_row(r));
    }

    println!("\nFinal Statistics:");
    print!("{}", ida.print_all_stats(StatsFormat::Table)?);
    if let Some(path) = csv_path {
        std::fs::write(path, ida.print_all_stats(StatsFormat::Csv)?)?;
    }

    let err = roberts::check_ans(ida.y());
    if err < 1.0 {
        Ok(ExitCode::SUCCESS)
    } else {
        println!("\nSUNDIALS_WARNING: check_ans error={}\n", roberts::c_g(err, 6));
        Ok(ExitCode::FAILURE)
    }
}
