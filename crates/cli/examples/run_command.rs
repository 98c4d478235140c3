//! Runs `ftarm` commands from a program, the same as the installed command would: here the
//! forward kinematics of the paper's arm at its operating point θe, as one JSON line, and a
//! bad command line, which is an error naming the cause.
//!
//! ```sh
//! cargo run -p ftarm-cli --example run_command
//! ```

fn main() -> anyhow::Result<()> {
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json");
    ftarm_cli::run_args(
        "ftarm",
        [
            "ftarm",
            "fk",
            "--robot",
            robot,
            "--q",
            "60,-4,45,-31,0",
            "--deg",
            "--json",
        ],
    )?;
    if let Err(e) = ftarm_cli::run_args("ftarm", ["ftarm", "fk", "--robot", robot]) {
        println!("refused: {e}");
    }
    Ok(())
}
