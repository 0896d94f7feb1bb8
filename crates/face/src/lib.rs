//! The face: head anatomy, and (to come) the generic face atlas, muscles and osteotomy
//! plans.
//!
//! [`anatomy`] is a parametric adult head in DICOM LPS millimetres built from smooth
//! implicit primitives: signed-distance-like functions for the skin and each bone segment,
//! projections onto them, and named cephalometric landmarks.

pub mod anatomy;
