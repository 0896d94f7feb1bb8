//! `maxillo`: biomechanical finite-element models for maxillofacial surgery.
//!
//! A thin binary: each subcommand group lives in its own module, validates its flags into a
//! config, then calls the library crates. Every error that reaches `main` is reported as one
//! paragraph on stderr with exit code 2; nothing is left half-written.

mod airway;
mod ct;
mod demo;
mod example;
mod face;
mod output;
mod plot;
mod progress;
mod render;
mod results;
mod solve;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// maxillo: predicts what maxillofacial surgery does to a patient with finite-element models.
///
/// Units: decks are unit-agnostic (as in Abaqus/CalculiX); the face model works in mm, N, MPa,
/// tonne/mm^3, s; the airway model in SI. Patient coordinates are DICOM LPS in mm.
#[derive(Parser, Debug)]
#[command(name = "maxillo", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Solve an Abaqus/CalculiX input deck.
    Solve(solve::Args),
    /// Run one of the paper's worked examples.
    #[command(subcommand)]
    Example(example::Example),
    /// CT volumes: synthetic head phantoms and surface extraction.
    #[command(subcommand)]
    Ct(ct::Command),
    /// The generic face model (atlas) and its muscles (mm, N, MPa).
    #[command(subcommand)]
    Face(face::Command),
    /// Upper-airway model for sleep apnea: velum and airflow (SI units).
    #[command(subcommand)]
    Airway(airway::Command),
    /// Run the whole pipeline on built-in data.
    Demo(demo::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Solve(args) => solve::run(&args),
        Command::Example(ex) => example::run(&ex),
        Command::Ct(cmd) => ct::run(&cmd),
        Command::Face(cmd) => face::run(&cmd),
        Command::Airway(cmd) => airway::run(&cmd),
        Command::Demo(args) => demo::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", output::paragraph(&err));
            ExitCode::from(2)
        }
    }
}
