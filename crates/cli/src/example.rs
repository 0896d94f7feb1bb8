//! `maxillo example ...`: the paper's worked examples.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Subcommand;

#[derive(Subcommand, Debug)]
pub enum Example {
    /// The paper's Figures 1-2: a soft square on a plane under vertical forces.
    SquareBlock {
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn run(ex: &Example) -> Result<()> {
    match ex {
        Example::SquareBlock { .. } => bail!("not available yet"),
    }
}
