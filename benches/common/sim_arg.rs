//! The `backend=rapier|native` argument the closed-loop benches share.

use gaitlab::sim::{Backend, SimOptions};

/// The simulator of `backend=rapier|native` among the arguments, at the default step. The
/// default is native, the backend both robots' experiments run on, so a bench (or a replay of an
/// eval stage's episodes) runs on the physics that produced the experiments' numbers.
pub fn sim_arg(args: &[String]) -> SimOptions {
    let backend = match args.iter().find_map(|a| a.strip_prefix("backend=")) {
        Some("native") | None => Backend::Native,
        Some("rapier") => Backend::Rapier,
        Some(other) => panic!("backend={other}: expected rapier or native"),
    };
    SimOptions {
        backend,
        ..SimOptions::default()
    }
}

/// The arguments other than `backend=...`, for the benches that read positional ones.
pub fn without_sim_arg(args: &[String]) -> Vec<String> {
    args.iter()
        .filter(|a| !a.starts_with("backend="))
        .cloned()
        .collect()
}
