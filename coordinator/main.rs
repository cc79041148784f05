//! The `coordinator` binary: see `coordinator --help`.
fn main() {
    std::process::exit(hapf_coordinator::cli::main());
}
