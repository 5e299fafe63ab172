//! kirchhoff-model
