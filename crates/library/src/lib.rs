//! kirchhoff-library
