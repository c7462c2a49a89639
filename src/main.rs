//! `rotorsweep`: the command line. It only parses arguments and wires the crates together:
//! the numerics live in `rotorsweep-kernel`, the job spec in `rotorsweep-spec`, and so on.
//!
//! Exit codes: 0 success, 1 a runtime failure, 2 bad input (flags, spec, files).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;

/// Bifurcation sweeps of a fractional-order-damped rub-impact Jeffcott rotor.
#[derive(Parser, Debug)]
#[command(name = "rotorsweep", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Compute one point locally and print its regime, LLE and Poincare samples.
    Point(cmd::point::PointArgs),
    /// Run a job spec locally (no server), with a progress bar on a terminal.
    Sweep(cmd::sweep::SweepArgs),
    /// Run the HTTP API, the dashboard and the in-process workers.
    // Boxed: its many flags make it several times the size of every other command.
    Serve(Box<cmd::serve::ServeArgs>),
    /// A remote worker: lease points from a server over HTTP, compute, report.
    Worker(cmd::worker::WorkerArgs),
    /// Reproduce the paper's figures and write the reproduction report.
    Reproduce(rotorsweep_reproduce::ReproduceArgs),
    /// Manage users: add, list, disable, enable.
    #[command(subcommand)]
    User(cmd::account::UserCommand),
    /// Manage API tokens: create, list, revoke.
    #[command(subcommand)]
    Token(cmd::account::TokenCommand),
    /// Show the audit log (who did what), newest first.
    Audit(cmd::account::AuditArgs),
    /// Copy the database consistently while a server may be using it.
    Backup(cmd::account::BackupArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Point(args) => cmd::point::run(args),
        Command::Sweep(args) => cmd::sweep::run(args),
        Command::Serve(args) => cmd::serve::serve(*args),
        Command::User(cmd) => cmd::account::user(cmd),
        Command::Token(cmd) => cmd::account::token(cmd),
        Command::Audit(args) => cmd::account::audit_log(args),
        Command::Backup(args) => cmd::account::backup(args),
        Command::Worker(args) => cmd::worker::run(args),
        Command::Reproduce(args) => cmd::reproduce(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rotorsweep: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
