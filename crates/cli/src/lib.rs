//! ftarm-cli: ftarm's command line, the `ftarm` binary (`cargo install --path crates/cli`) and
//! the shared body of `cargo xtask` (the repository's runner, which calls [`main_as`]).
//!
//! Each subcommand lives in its own module, which defines a `clap` subcommand enum `Cmd`
//! flattened into the command line here, and a `run` function. No physics lives here: modules
//! parse arguments, load files, call the library crates and ftarm-report, and print.
//!
//! Every error reaches [`main_as`], which prints it on one line to stderr and exits with code 2.
//! [`run_args`] is the same without the process: the parsed command's result, for a caller
//! that wants the error.
//!
//! ```
//! // `ftarm scenario --list`, the named scenarios of fixtures/scenarios/, one per line.
//! ftarm_cli::run_args("ftarm", ["ftarm", "scenario", "--list"])?;
//! // A bad command line is an error naming the cause, not an exit.
//! let e = ftarm_cli::run_args("ftarm", ["ftarm", "no-such-command"]).unwrap_err();
//! assert!(e.to_string().contains("no-such-command"), "{e}");
//! # Ok::<(), anyhow::Error>(())
//! ```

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
mod fmeca_cmd;
mod fta_cmd;
mod ident_cmd;
mod kin_cmd;
mod monitor_cmd;
mod scenario_cmd;
mod sweep_cmd;

use clap::{Parser, Subcommand};

/// ftarm: fault-tolerant robot manipulators, after Noureddine, Larroque & Rotella (2009).
#[derive(Parser)]
#[command(name = "ftarm", version, about)]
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
    Fmeca(fmeca_cmd::Cmd),
    #[command(flatten)]
    Fta(fta_cmd::Cmd),
    #[command(flatten)]
    Scenario(scenario_cmd::Cmd),
    #[command(flatten)]
    Bench(bench_cmd::Cmd),
    #[command(flatten)]
    Ident(ident_cmd::Cmd),
    #[command(flatten)]
    Monitor(monitor_cmd::Cmd),
    #[command(flatten)]
    Sweep(sweep_cmd::Cmd),
}

/// The command line of the program called `name` (`ftarm`, `cargo xtask`): its help and its
/// error hints name it.
fn command(name: &'static str) -> clap::Command {
    use clap::CommandFactory;
    Cli::command().name(name)
}

/// clap's error as one line: its first line (the message), then where to look (`NAME … --help`).
fn one_line(name: &str, e: &clap::Error, args: &[String]) -> String {
    use clap::CommandFactory;
    use clap::error::ErrorKind;
    let text = e.render().to_string();
    // The message is the first paragraph (up to the blank line before `Usage:`); a list such
    // as "the following required arguments were not provided:" continues on indented lines,
    // joined here.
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
    // The subcommands given (`campaign merge`), if any, so that the hint names the innermost
    // one's own --help.
    let mut cmd = Cli::command();
    let mut path = Vec::new();
    for a in args.iter().skip(1) {
        match cmd.find_subcommand(a) {
            Some(s) => {
                let s = s.clone();
                path.push(a.as_str());
                cmd = s;
            }
            None => break,
        }
    }
    let help = match path.is_empty() {
        false => format!("{name} {} --help", path.join(" ")),
        true => format!("{name} --help"),
    };
    format!("error: {first} (see `{help}`)")
}

/// Runs the parsed command.
fn dispatch(cli: Cli) -> anyhow::Result<()> {
    let result = match cli.command {
        Command::Kinematics(c) => kin_cmd::run(c),
        Command::Dynamics(c) => dyn_cmd::run(c),
        Command::Control(c) => control_cmd::run(c),
        Command::Fdi(c) => fdi_cmd::run(c),
        Command::Fmea(c) => fmea_cmd::run(c),
        Command::Fmeca(c) => fmeca_cmd::run(c),
        Command::Fta(c) => fta_cmd::run(c),
        Command::Scenario(c) => scenario_cmd::run(c),
        Command::Bench(c) => bench_cmd::run(c),
        Command::Ident(c) => ident_cmd::run(c),
        Command::Monitor(c) => monitor_cmd::run(c),
        Command::Sweep(c) => sweep_cmd::run(c),
    };
    if result.is_ok() {
        cli_util::print_notes();
    }
    result
}

/// Parses `args` (the program's name first) as the program `name` and runs the command;
/// `--help` and `--version` print and succeed. A bad command line is an error with clap's
/// one-line message.
pub fn run_args<I, T>(name: &'static str, args: I) -> anyhow::Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<String>,
{
    use clap::FromArgMatches;
    use clap::error::ErrorKind;
    let args: Vec<String> = args.into_iter().map(Into::into).collect();
    let parsed = command(name)
        .try_get_matches_from(&args)
        .and_then(|m| Cli::from_arg_matches(&m));
    match parsed {
        Ok(cli) => dispatch(cli),
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            outp!("{e}");
            Ok(())
        }
        Err(e) => anyhow::bail!("{}", &one_line(name, &e, &args)["error: ".len()..]),
    }
}

/// The whole program `name` (`ftarm`, `cargo xtask`): parses the process's arguments, runs the
/// command, prints every error on one line to stderr and exits with code 2 on failure. `--help`
/// and `--version` are not errors: clap prints them as usual and exits 0.
pub fn main_as(name: &'static str) {
    use clap::FromArgMatches;
    use clap::error::ErrorKind;
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    let cli = match command(name)
        .try_get_matches_from(&args)
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(cli) => cli,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            e.exit()
        }
        Err(e) => {
            let args: Vec<String> = args.iter().map(|a| a.to_string_lossy().into()).collect();
            eprintln!("{}", one_line(name, &e, &args));
            std::process::exit(2);
        }
    };
    if let Err(e) = dispatch(cli) {
        // One line naming the cause: anyhow's `{:#}` joins the context chain with ": ".
        let line = format!("{e:#}").replace('\n', " ");
        eprintln!("error: {line}");
        std::process::exit(2);
    }
}
