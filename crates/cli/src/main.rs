//! `ftarm`: the command line of ftarm-cli (`cargo install --path crates/cli`).

fn main() {
    ftarm_cli::main_as("ftarm");
}
