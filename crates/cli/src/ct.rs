//! `maxillo ct ...`: synthetic head CT and surface extraction.

use anyhow::{bail, Result};
use clap::Subcommand;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Rasterise a synthetic head into a CT volume with known surfaces.
    Phantom,
}

pub fn run(cmd: &Command) -> Result<()> {
    match cmd {
        Command::Phantom => bail!("maxillo ct phantom is not available yet"),
    }
}
