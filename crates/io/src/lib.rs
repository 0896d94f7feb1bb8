//! maxillo-io: the file formats of maxillo.
//!
//! - [`deck`]: Abaqus/CalculiX `.inp` input decks, read into a [`maxillo_fem::model::Model`].
//! - [`vtu`]: VTK XML unstructured grids (`.vtu`) and time-series indexes (`.pvd`) for
//!   ParaView.
//! - [`csv`]: nodal displacement tables, and CalculiX's `.dat` displacement output.
//! - [`calculix`]: running CalculiX on a deck for comparisons, with committed answers.
//! - [`atomic`]: whole-or-nothing file writes, used by every writer here.

pub mod atomic;
pub mod calculix;
pub mod csv;
pub mod deck;
pub mod vtu;
