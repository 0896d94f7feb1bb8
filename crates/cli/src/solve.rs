//! `maxillo solve DECK.inp --out DIR`.

use std::path::PathBuf;

use anyhow::{bail, Result};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The Abaqus/CalculiX input deck.
    pub deck: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &Args) -> Result<()> {
    bail!("cannot solve {}: not available yet", args.deck.display())
}
