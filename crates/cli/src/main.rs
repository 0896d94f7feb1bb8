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
mod osteotomy;
mod output;
mod patient;
mod planner;
mod plot;
mod progress;
mod render;
mod results;
mod serve;
mod solve;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// maxillo: predicts what maxillofacial surgery does to a patient with finite-element models.
///
/// Units: decks are unit-agnostic (as in Abaqus/CalculiX); the face model works in mm, N, MPa,
/// tonne/mm^3, s; the airway model in SI. Patient coordinates are DICOM LPS in mm.
#[derive(Parser, Debug)]
#[command(name = "maxillo", version, about, long_about = None)]
struct Cli {
    /// How VTU files store their arrays: compressed (binary, zlib; what ParaView writes) or
    /// ascii (text).
    #[arg(long, global = true, value_enum, default_value_t = VtuFormat::Compressed)]
    vtu: VtuFormat,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum VtuFormat {
    Compressed,
    Ascii,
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
    /// The surgical planner in the browser, on 127.0.0.1 (until Ctrl-C).
    Serve(serve::Args),
}

/// The output folder of a command that writes one (`ct phantom` writes files and stages them
/// itself).
fn out_folder(cmd: &mut Command) -> Option<&mut PathBuf> {
    match cmd {
        Command::Solve(a) => Some(&mut a.out),
        Command::Example(example::Example::SquareBlock(a)) => Some(&mut a.out),
        Command::Ct(ct::Command::Phantom(_)) => None,
        Command::Ct(ct::Command::Surfaces(a)) => Some(&mut a.out),
        Command::Ct(ct::Command::Demo { out }) => Some(out),
        Command::Face(face::Command::Atlas(a)) => Some(&mut a.out),
        Command::Face(face::Command::Muscle(a)) => Some(&mut a.out),
        Command::Face(face::Command::Match(a)) => Some(&mut a.out),
        Command::Face(face::Command::Osteotomy(a)) => Some(&mut a.out),
        Command::Face(face::Command::Planner(a)) => Some(&mut a.out),
        Command::Airway(airway::Command::Simulate(a)) => Some(&mut a.out),
        Command::Airway(airway::Command::Sweep(a)) => Some(&mut a.out),
        Command::Airway(airway::Command::Pcrit(a)) => Some(&mut a.out),
        Command::Demo(a) => Some(&mut a.out),
        Command::Serve(_) => None,
    }
}

fn dispatch(cmd: &Command) -> anyhow::Result<()> {
    match cmd {
        Command::Solve(args) => solve::run(args),
        Command::Example(ex) => example::run(ex),
        Command::Ct(cmd) => ct::run(cmd),
        Command::Face(cmd) => face::run(cmd),
        Command::Airway(cmd) => airway::run(cmd),
        Command::Demo(args) => demo::run(args),
        Command::Serve(args) => serve::run(args),
    }
}

/// Runs the command into a staging folder and puts it in place of `--out` when complete.
fn run(mut command: Command) -> anyhow::Result<()> {
    let Some(out) = out_folder(&mut command) else {
        return dispatch(&command);
    };
    let target = out.clone();
    let stage = output::Staged::begin(&target)?;
    *out = stage.path().to_path_buf();
    match dispatch(&command) {
        Ok(()) => {
            stage.commit()?;
            eprintln!("wrote {}", output::describe_folder(&target));
            Ok(())
        }
        Err(e) if e.is::<output::KeptFailure>() => {
            let e = stage.rename_error(e);
            stage.commit()?;
            Err(e.context(format!(
                "what was done is in {} (summary.json says where the run stopped)",
                target.display()
            )))
        }
        Err(e) => Err(stage.rename_error(e)),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    results::set_vtu_encoding(match cli.vtu {
        VtuFormat::Compressed => maxillo_io::vtu::Encoding::Compressed,
        VtuFormat::Ascii => maxillo_io::vtu::Encoding::Ascii,
    });
    output::install_interrupt_handler();
    let result = run(cli.command);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", output::paragraph(&err));
            ExitCode::from(2)
        }
    }
}
