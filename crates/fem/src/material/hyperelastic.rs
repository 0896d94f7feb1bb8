//! Finite-strain hyperelastic laws.
