//! kirchhoff-compiler
