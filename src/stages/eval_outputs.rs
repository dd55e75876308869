//! What an eval instance leaves behind, computed from its episodes alone: the episode table,
//! `eval.json` and the summary metrics. An unsharded eval and the merge of a sharded one both
//! write through [`write_eval_outputs`], so their outputs are byte-identical.

use std::path::Path;

use serde_json::json;

use crate::engine::stage::{StageError, Summary};
use crate::sim::Push;

use super::table::{episodes_table, Episode};

/// File of an eval instance's headline numbers inside its output.
pub const EVAL_INFO_FILE: &str = "eval.json";

/// Stem of the episode table (`episodes.parquet` and `episodes.csv`).
pub const EPISODES_STEM: &str = "episodes";

/// Writes the episode table and `eval.json` of grid `grid`'s episodes for `policy` and `seed`,
/// and returns the stage summary.
pub fn write_eval_outputs(
    out: &Path,
    grid: &str,
    policy: &str,
    seed: u64,
    episodes: &[Episode],
) -> Result<Summary, StageError> {
    episodes_table(episodes).write(&out.join(EPISODES_STEM))?;
    let n = episodes.len();
    let survived = episodes.iter().filter(|e| e.survived()).count();
    let survival = survived as f64 / n.max(1) as f64;
    let mean_eps = episodes.iter().map(|e| e.scaled_error).sum::<f64>() / n.max(1) as f64;
    let ood: Vec<&Episode> = episodes.iter().filter(|e| !e.in_distribution).collect();
    let ood_survival = if ood.is_empty() {
        f64::NAN
    } else {
        ood.iter().filter(|e| e.survived()).count() as f64 / ood.len() as f64
    };
    std::fs::write(
        out.join(EVAL_INFO_FILE),
        serde_json::to_vec_pretty(&json!({
            "grid": grid,
            "policy": policy,
            "seed": seed,
            "episodes": n,
            "survival_rate": survival,
            "mean_scaled_error": mean_eps,
            "ood_survival_rate": ood_survival,
        }))?,
    )?;
    let mut s = Summary::default()
        .metric("survival_rate", survival)
        .metric("mean_scaled_error", mean_eps);
    if ood_survival.is_finite() {
        s = s.metric("ood_survival_rate", ood_survival);
    }
    Ok(s)
}

/// Gait switches as `gaitlab episode --switch` reads them: `t:gait,t:gait`.
pub fn switches_arg(switches: &[(f64, String)]) -> String {
    switches
        .iter()
        .map(|(t, g)| format!("{t}:{g}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Pushes as `gaitlab episode --push` items (`link:t:fx,fy,fz:duration`), space-separated.
pub fn pushes_arg(pushes: &[Push]) -> String {
    pushes
        .iter()
        .map(Push::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::episode_cmd::parse_switches;

    #[test]
    fn schedules_print_as_the_episode_command_reads_them() {
        let switches = vec![(2.5, "run".to_string()), (0.1 + 0.2, "walk".to_string())];
        let text = switches_arg(&switches);
        assert_eq!(text, "2.5:run,0.30000000000000004:walk");
        assert_eq!(parse_switches(&text).expect("parses"), switches);
        let pushes = vec![
            Push {
                link: "base".into(),
                start: 1.5,
                duration: 0.1,
                force: [3.0, -2.25, 1e-3],
            },
            Push {
                link: "base".into(),
                start: 7.0,
                duration: 0.25,
                force: [0.0, 1.0 / 3.0, 0.0],
            },
        ];
        let text = pushes_arg(&pushes);
        assert_eq!(
            text,
            "base:1.5:3,-2.25,0.001:0.1 base:7:0,0.3333333333333333,0:0.25"
        );
        let back: Vec<Push> = text
            .split(' ')
            .map(|p| Push::parse(p).expect("parses"))
            .collect();
        assert_eq!(back, pushes);
        assert_eq!(switches_arg(&[]), "");
        assert_eq!(pushes_arg(&[]), "");
    }
}
