//! The `gaitlab` binary: see `gaitlab --help`.

fn main() -> std::process::ExitCode {
    gaitlab::cli::main()
}
