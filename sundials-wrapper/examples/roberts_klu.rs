//! Port of SUNDIALS' `idaRoberts_klu.c` (Robertson kinetics, KLU sparse
//! solver with the CSR user Jacobian `jacrobCSR`, two root functions) through
//! the safe wrapper. Prints the same table and final statistics as the C
//! program.
//!
//! `cargo run --release -p sundials-wrapper --example roberts_klu [-- --csc]`
//! (`--csc` uses the example's unused `jacrobCSC` with a CSC matrix instead).

#[allow(dead_code)]
#[path = "../shared/roberts.rs"]
mod roberts;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let solver = if std::env::args().any(|a| a == "--csc") {
        roberts::Solver::KluCsc
    } else {
        roberts::Solver::KluCsr
    };

    print!("{}", roberts::header("klu"));
    let mut ida = roberts::build(solver)?;
    let rows = roberts::run(&mut ida)?;
    for r in &rows {
        print!("{}", roberts::format_row(r));
    }

    let s = ida.stats()?;
    println!("\nFinal Run Statistics: \n");
    println!("Number of steps                    = {}", s.steps);
    println!("Number of residual evaluations     = {}", s.residual_evals);
    println!("Number of Jacobian evaluations     = {}", s.jacobian_evals);
    println!("Number of nonlinear iterations     = {}", s.nonlinear_iters);
    println!("Number of error test failures      = {}", s.error_test_fails);
    println!("Number of nonlinear conv. failures = {}", s.nonlinear_conv_fails);
    println!("Number of step solver failures     = {}", s.step_solve_fails);
    println!("Number of root fn. evaluations     = {}", s.root_evals);
    Ok(())
}
