//! `cargo xtask …`: ftarm's command line. The only place that knows every crate.
//!
//! Each subcommand lives in its own module, which defines a `clap` subcommand enum `Cmd`
//! flattened into [`Command`] here, and a `run` function. No physics lives here: modules
//! parse arguments, load files, call the libraries and write outputs.
//!
//! Every error reaches [`main`], which prints it on one line to stderr and exits with code 2.

mod accom_cmd;
mod bench_cmd;
#[allow(dead_code)] // shared helpers; each subcommand uses some of them
mod cli_util;
mod control_cmd;
mod dyn_cmd;
mod fdi_cmd;
mod fmea_cmd;
mod kin_cmd;
mod scenario_cmd;

use clap::{Parser, Subcommand};

/// ftarm: fault-tolerant robot manipulators, after Noureddine, Larroque & Rotella (2009).
#[derive(Parser)]
#[command(name = "cargo xtask", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    #[command(flatten)]
    Kinematics(kin_cmd::Cmd),
    #[command(flatten)]
    Dynamics(dyn_cmd::Cmd),
    #[command(flatten)]
    Control(control_cmd::Cmd),
    #[command(flatten)]
    Fdi(fdi_cmd::Cmd),
    #[command(flatten)]
    Fmea(fmea_cmd::Cmd),
    #[command(flatten)]
    Scenario(scenario_cmd::Cmd),
    #[command(flatten)]
    Bench(bench_cmd::Cmd),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Kinematics(c) => kin_cmd::run(c),
        Command::Dynamics(c) => dyn_cmd::run(c),
        Command::Control(c) => control_cmd::run(c),
        Command::Fdi(c) => fdi_cmd::run(c),
        Command::Fmea(c) => fmea_cmd::run(c),
        Command::Scenario(c) => scenario_cmd::run(c),
        Command::Bench(c) => bench_cmd::run(c),
    };
    if let Err(e) = result {
        // One line naming the cause: anyhow's `{:#}` joins the context chain with ": ".
        let line = format!("{e:#}").replace('\n', " ");
        eprintln!("error: {line}");
        std::process::exit(2);
    }
}
