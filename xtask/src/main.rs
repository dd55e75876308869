//! `cargo xtask <command>`: the same commands as the `gaitlab` binary (run, plan, diff, why,
//! show, gc), built optimised, plus developer chores (`bench-engine`, `figures`).

mod bench_engine;
mod figures;

use std::process::ExitCode;

/// A developer chore: its arguments in, an error to print out.
type Chore = fn(Vec<String>) -> Result<(), Box<dyn std::error::Error>>;

fn main() -> ExitCode {
    let chore: Option<Chore> = match std::env::args().nth(1).as_deref() {
        Some("bench-engine") => Some(bench_engine::run),
        Some("figures") => Some(figures::run),
        _ => None,
    };
    match chore {
        Some(run) => match run(std::env::args().skip(2).collect()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        None => gaitlab::cli::main(),
    }
}
