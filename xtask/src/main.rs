//! `cargo xtask …`: ftarm's command line. The only place that knows every crate.
//!
//! Each subcommand lives in its own module, which defines a `clap` subcommand enum `Cmd`
//! flattened into [`Command`] here, and a `run` function. No physics lives here: modules
//! parse arguments, load files, call the libraries and write outputs.
//!
//! Every error reaches [`main`], which prints it on one line to stderr and exits with code 2.

// Every command prints through these (declared before the modules so that they see them).
/// `println!` through `cli_util::out`: a closed pipe ends the program quietly (exit 0).
macro_rules! outln {
    () => { $crate::cli_util::out(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::cli_util::out(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `print!` through `cli_util::out`.
macro_rules! outp {
    ($($arg:tt)*) => { $crate::cli_util::out(format_args!($($arg)*)) };
}

mod accom_cmd;
mod bench_cmd;
#[allow(dead_code)] // shared helpers; each subcommand uses some of them
mod cli_util;
mod control_cmd;
mod dyn_cmd;
mod fdi_cmd;
mod fmea_cmd;
mod fta_cmd;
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
    Fta(fta_cmd::Cmd),
    #[command(flatten)]
    Scenario(scenario_cmd::Cmd),
    #[command(flatten)]
    Bench(bench_cmd::Cmd),
}

/// clap's error as one line: its first line (the message), then where to look. `--help` and
/// `--version` are not errors: clap prints them as usual and exits 0.
fn parse_or_exit() -> Cli {
    use clap::CommandFactory;
    use clap::error::ErrorKind;
    match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                e.exit();
            }
            let text = e.render().to_string();
            // The message is the first paragraph (up to the blank line before `Usage:`); a
            // list such as "the following required arguments were not provided:" continues
            // on indented lines, joined here.
            let message = text
                .lines()
                .map(str::trim)
                .skip_while(|l| l.is_empty())
                .take_while(|l| !l.is_empty())
                .collect::<Vec<_>>()
                .join(" ");
            let message = message.strip_prefix("error:").unwrap_or(&message).trim();
            let first = match e.kind() {
                // clap would print the whole help on stderr here.
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => "no command given",
                _ if message.is_empty() => "invalid command line",
                _ => message,
            };
            // The subcommands given (`campaign merge`), if any, so that the hint names the
            // innermost one's own --help.
            let mut cmd = Cli::command();
            let mut path = Vec::new();
            for a in std::env::args().skip(1) {
                match cmd.find_subcommand(&a) {
                    Some(s) => {
                        let s = s.clone();
                        path.push(a);
                        cmd = s;
                    }
                    None => break,
                }
            }
            let help = match path.is_empty() {
                false => format!("cargo xtask {} --help", path.join(" ")),
                true => "cargo xtask --help".to_string(),
            };
            eprintln!("error: {first} (see `{help}`)");
            std::process::exit(2);
        }
    }
}

fn main() {
    let cli = parse_or_exit();
    let result = match cli.command {
        Command::Kinematics(c) => kin_cmd::run(c),
        Command::Dynamics(c) => dyn_cmd::run(c),
        Command::Control(c) => control_cmd::run(c),
        Command::Fdi(c) => fdi_cmd::run(c),
        Command::Fmea(c) => fmea_cmd::run(c),
        Command::Fta(c) => fta_cmd::run(c),
        Command::Scenario(c) => scenario_cmd::run(c),
        Command::Bench(c) => bench_cmd::run(c),
    };
    if result.is_ok() {
        cli_util::print_notes();
    }
    if let Err(e) = result {
        // One line naming the cause: anyhow's `{:#}` joins the context chain with ": ".
        let line = format!("{e:#}").replace('\n', " ");
        eprintln!("error: {line}");
        std::process::exit(2);
    }
}
