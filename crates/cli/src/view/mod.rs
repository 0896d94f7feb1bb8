//! What the commands draw: the software renderer of surfaces (`render`) and the 2D plots
//! (`plot`), both written as PNG with titles, views and colour bars.

pub mod plot;
pub mod render;
