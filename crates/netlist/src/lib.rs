//! kirchhoff-netlist
