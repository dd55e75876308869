//! `cargo xtask <command>`: the same commands as the `gaitlab` binary (run, plan, diff, why,
//! show, gc), built optimised, plus developer chores (`bench-engine`, `figures`).

mod bench_engine;
mod figures;

use std::process::ExitCode;

fn main() -> ExitCode {
    if std::env::args().nth(1).as_deref() == Some("bench-engine") {
        return match bench_engine::run(std::env::args().skip(2).collect()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    if std::env::args().nth(1).as_deref() == Some("figures") {
        return match figures::run(std::env::args().skip(2).collect()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    gaitlab::cli::main()
}
