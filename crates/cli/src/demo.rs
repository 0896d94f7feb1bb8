//! `maxillo demo --out DIR`: the whole pipeline on built-in data.

use std::path::PathBuf;

use anyhow::{bail, Result};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &Args) -> Result<()> {
    bail!("demo into {} is not available yet", args.out.display())
}
