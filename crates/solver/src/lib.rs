//! kirchhoff-solver
