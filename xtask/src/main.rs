//! `cargo xtask …`: the repository's runner (`cargo run -p xtask --release`, .cargo/config.toml).
//!
//! It holds no logic: every command — `reproduce`, `bench`, the scenarios and the rest — is
//! ftarm-cli's, the same as the installed `ftarm` command's, with `cargo xtask` as the name in
//! the help and the error hints.

fn main() {
    ftarm_cli::main_as("cargo xtask");
}
