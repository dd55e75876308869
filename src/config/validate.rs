//! Range and consistency checks that serde's types cannot express (lo <= hi, step > 0, ...).
//!
//! Each section implements [`Validate`]; a new key adds its check next to its siblings.

use std::collections::BTreeSet;

use super::schema::*;
use crate::goal::GoalSpec;
use crate::policy::KeepWeights;

/// One failed check: the offending key path (`rollout.vx`, `eval.0.vx.step`) and what was wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Dotted key path; array elements are numbered from 0.
    pub path: String,
    /// What was expected.
    pub expected: String,
    /// What was found.
    pub found: String,
}

/// Collects violations under a key prefix.
pub struct Checker<'a> {
    prefix: String,
    out: &'a mut Vec<Violation>,
}

impl<'a> Checker<'a> {
    /// A checker writing into `out` with no prefix.
    pub fn new(out: &'a mut Vec<Violation>) -> Self {
        Self {
            prefix: String::new(),
            out,
        }
    }

    /// A checker for the sub-tree `key`.
    pub fn at(&mut self, key: &str) -> Checker<'_> {
        let prefix = if self.prefix.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.prefix)
        };
        Checker {
            prefix,
            out: &mut *self.out,
        }
    }

    fn path(&self, key: &str) -> String {
        if key.is_empty() {
            self.prefix.clone()
        } else if self.prefix.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    /// Records a violation at `key` unless `ok`.
    pub fn check(
        &mut self,
        ok: bool,
        key: &str,
        expected: impl Into<String>,
        found: impl std::fmt::Display,
    ) {
        if !ok {
            let path = self.path(key);
            self.out.push(Violation {
                path,
                expected: expected.into(),
                found: found.to_string(),
            });
        }
    }

    /// `value > 0` (and finite).
    pub fn positive(&mut self, key: &str, value: f64) {
        self.check(value.is_finite() && value > 0.0, key, "a number > 0", value);
    }

    /// `value >= 0` (and finite).
    pub fn non_negative(&mut self, key: &str, value: f64) {
        self.check(
            value.is_finite() && value >= 0.0,
            key,
            "a number >= 0",
            value,
        );
    }

    /// `value` in `[0, 1]`.
    pub fn probability(&mut self, key: &str, value: f64) {
        self.check(
            (0.0..=1.0).contains(&value),
            key,
            "a probability in [0, 1]",
            value,
        );
    }

    /// `lo <= hi`, both finite.
    pub fn range(&mut self, key: &str, r: [f64; 2]) {
        self.check(
            r[0].is_finite() && r[1].is_finite() && r[0] <= r[1],
            key,
            "a range [lo, hi] with lo <= hi",
            format!("[{}, {}]", r[0], r[1]),
        );
    }
}

/// A section that can check its own values.
pub trait Validate {
    /// Appends every violation found to the checker.
    fn validate(&self, c: &mut Checker<'_>);
}

impl Validate for Config {
    fn validate(&self, c: &mut Checker<'_>) {
        self.experiment.validate(&mut c.at("experiment"));
        self.robot.validate(&mut c.at("robot"));
        self.expert.validate(&mut c.at("expert"));
        self.rollout.validate(&mut c.at("rollout"));
        {
            // A gait the expert does not know would fail the first collect batch, after the
            // whole DAG was planned; here it fails at its own line.
            let kind = self.expert.kind;
            let mut r = c.at("rollout");
            let mut g = r.at("gaits");
            for name in self.rollout.gaits.keys() {
                g.check(
                    kind.gaits().contains(&name.as_str()),
                    name,
                    format!(
                        "a gait of the `{}` expert ({})",
                        kind.as_str(),
                        kind.gaits().join(", ")
                    ),
                    format!("{name:?}"),
                );
            }
        }
        {
            let mut g = c.at("goals");
            for (name, spec) in &self.goals {
                let mut gc = g.at(name);
                gc.check(
                    is_identifier(name),
                    "",
                    "a goal name of letters, digits, `_` or `-`",
                    format!("{name:?}"),
                );
                spec.validate(&mut gc);
            }
        }
        self.network.validate(&mut c.at("network"));
        self.train.validate(&mut c.at("train"));
        let mut names = BTreeSet::new();
        let mut e = c.at("eval");
        for (i, grid) in self.eval.iter().enumerate() {
            let mut gc = e.at(&i.to_string());
            gc.check(
                names.insert(grid.name.clone()),
                "name",
                "a grid name unique in the experiment",
                format!("a second grid named `{}`", grid.name),
            );
            grid.validate(&mut gc);
            // The policies' gait one-hot is over the rollout's gaits: any other name has no
            // column, and the expert reference would run a gait no policy was trained on.
            for (j, g) in grid.gaits.iter().enumerate() {
                let known: Vec<&str> = self.rollout.gaits.keys().map(String::as_str).collect();
                gc.at("gaits").check(
                    self.rollout.gaits.contains_key(g),
                    &j.to_string(),
                    format!("a gait of [rollout] gaits ({})", known.join(", ")),
                    format!("{g:?}"),
                );
            }
        }
        if let Some(d) = &self.dagger {
            let mut dc = c.at("dagger");
            d.validate(&mut dc);
            for (i, g) in d.goals.iter().enumerate() {
                let known: Vec<&str> = self.goals.keys().map(String::as_str).collect();
                dc.at("goals").check(
                    self.goals.contains_key(g),
                    &i.to_string(),
                    format!("a goal of [goals] ({})", known.join(", ")),
                    format!("{g:?}"),
                );
            }
            dc.check(
                !self.goals.is_empty(),
                "",
                "at least one [goals] entry to run rounds for",
                "no goals",
            );
            if let Some(gaits) = &d.gaits {
                // The policies' gait one-hot is over the rollout's gaits.
                let known: Vec<&str> = self.rollout.gaits.keys().map(String::as_str).collect();
                for g in gaits.keys() {
                    dc.at("gaits").check(
                        self.rollout.gaits.contains_key(g),
                        g,
                        format!("a gait of [rollout] gaits ({})", known.join(", ")),
                        format!("{g:?}"),
                    );
                }
            }
        }
        self.plot.validate(&mut c.at("plot"));
    }
}

/// Rounds a DAgger section may ask for: round k's rollout ids start at k × 10^8 (u32).
pub const MAX_DAGGER_ROUNDS: u32 = 40;

impl Validate for DaggerSection {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            (1..=MAX_DAGGER_ROUNDS).contains(&self.rounds),
            "rounds",
            format!("1 to {MAX_DAGGER_ROUNDS} rounds"),
            self.rounds,
        );
        c.check(
            self.episodes_per_round >= 1,
            "episodes_per_round",
            "at least 1 episode",
            self.episodes_per_round,
        );
        c.positive("episode_s", self.episode_s);
        c.check(
            !self.beta.is_empty(),
            "beta",
            "at least one expert share",
            "[]",
        );
        for (i, b) in self.beta.iter().enumerate() {
            c.at("beta").probability(&i.to_string(), *b);
        }
        if let Some(e) = self.fine_tune_epochs {
            c.check(e >= 1, "fine_tune_epochs", "at least 1 epoch", e);
        }
        for (key, r) in [("vx", self.vx), ("vy", self.vy)] {
            if let Some(r) = r {
                c.range(key, r);
            }
        }
        if let Some(g) = &self.gaits {
            c.check(!g.is_empty(), "gaits", "at least one gait", "{}");
            for (name, w) in g {
                c.at("gaits").positive(name, *w);
            }
        }
    }
}

fn is_identifier(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
}

impl Validate for ExperimentSection {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            is_identifier(&self.name),
            "name",
            "a non-empty name of letters, digits, `_` or `-`",
            format!("{:?}", self.name),
        );
        c.check(!self.seeds.is_empty(), "seeds", "at least one seed", "[]");
        let unique: BTreeSet<_> = self.seeds.iter().collect();
        c.check(
            unique.len() == self.seeds.len(),
            "seeds",
            "distinct seeds",
            format!("{:?}", self.seeds),
        );
    }
}

impl Validate for RobotSection {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            is_identifier(&self.name),
            "name",
            "a robot name of letters, digits, `_` or `-`",
            format!("{:?}", self.name),
        );
        // A robot folder that is not there fails here, at the line that names it, rather than
        // when the first stage loads the robot.
        let dir = self.resolved_dir();
        let named = is_identifier(&self.name) || self.dir.is_some();
        if named && !std::path::Path::new(&dir).join("robot.toml").is_file() {
            // Listing robots/ only on failure keeps a valid config from reading the folder.
            let (key, expected) = match &self.dir {
                Some(_) => ("dir", "a folder holding robot.toml".to_string()),
                None => (
                    "name",
                    format!("a robot of robots/ ({})", shipped_robots().join(", ")),
                ),
            };
            c.check(
                false,
                key,
                expected,
                format!("{dir:?}, which has no robot.toml"),
            );
        }
    }
}

/// The robot folders under `robots/` of the working directory, sorted.
fn shipped_robots() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir("robots")
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("robot.toml").is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .collect();
    names.sort();
    names
}

impl Validate for ExpertSection {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            self.horizon_knots >= 1,
            "horizon_knots",
            "at least 1 knot",
            self.horizon_knots,
        );
        c.positive("knot_dt", self.knot_dt);
        c.positive("replan_hz", self.replan_hz);
        c.positive("mu", self.mu);
        c.non_negative("swing_height", self.swing_height);
        let mut w = c.at("weights");
        for (key, v) in [
            ("orientation", self.weights.orientation),
            ("position", self.weights.position),
            ("angular_velocity", self.weights.angular_velocity),
            ("linear_velocity", self.weights.linear_velocity),
        ] {
            w.check(
                v.iter().all(|x| x.is_finite() && *x >= 0.0),
                key,
                "weights >= 0",
                format!("{v:?}"),
            );
        }
        w.non_negative("force", self.weights.force);
    }
}

impl Validate for RolloutSection {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            self.n_rollouts >= 1,
            "n_rollouts",
            "at least 1 rollout",
            self.n_rollouts,
        );
        c.check(
            self.segments_per_rollout >= 1,
            "segments_per_rollout",
            "at least 1 segment",
            self.segments_per_rollout,
        );
        c.range("vx", self.vx);
        c.range("vy", self.vy);
        c.range("duration", self.duration);
        c.check(
            (0.0..=1.0).contains(&self.hold_velocity),
            "hold_velocity",
            "a probability in [0, 1]",
            self.hold_velocity,
        );
        c.check(
            self.duration[0] > 0.0,
            "duration",
            "durations > 0 s",
            self.duration[0],
        );
        c.check(!self.gaits.is_empty(), "gaits", "at least one gait", "{}");
        {
            let mut g = c.at("gaits");
            for (name, w) in &self.gaits {
                g.non_negative(name, *w);
            }
        }
        c.check(
            self.gaits.values().any(|w| *w > 0.0) || self.gaits.is_empty(),
            "gaits",
            "at least one weight > 0",
            "all weights 0",
        );
        c.positive("perturb_every_s", self.perturb_every_s);
        c.check(
            self.sample_every_ticks >= 1,
            "sample_every_ticks",
            "at least 1",
            self.sample_every_ticks,
        );
        let s = &self.sigma;
        let mut sc = c.at("sigma");
        for (k, v) in [
            ("base_pos", s.base_pos),
            ("base_ori", s.base_ori),
            ("joint_pos", s.joint_pos),
            ("base_lin_vel", s.base_lin_vel),
            ("base_ang_vel", s.base_ang_vel),
            ("joint_vel", s.joint_vel),
        ] {
            sc.non_negative(k, v);
        }
        self.pushes.validate(&mut c.at("pushes"));
        self.action_noise.validate(&mut c.at("action_noise"));
    }
}

impl Validate for ActionNoise {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            self.torque_fraction.is_finite() && (0.0..=1.0).contains(&self.torque_fraction),
            "torque_fraction",
            "a fraction of the torque limit in [0, 1]",
            self.torque_fraction,
        );
        c.positive("hold_s", self.hold_s);
    }
}

impl Validate for Pushes {
    fn validate(&self, c: &mut Checker<'_>) {
        c.probability("probability", self.probability);
        let ordered = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] <= r[1];
        let [f_lo, f_hi] = self.force_n.range();
        c.check(
            ordered([f_lo, f_hi]) && f_lo >= 0.0,
            "force_n",
            "a number >= 0 or a range [lo, hi] with 0 <= lo <= hi",
            format!("{:?}", self.force_n.range()),
        );
        let [d_lo, d_hi] = self.duration_s.range();
        c.check(
            ordered([d_lo, d_hi]) && d_lo >= 0.0 && d_hi > 0.0,
            "duration_s",
            "a number > 0 or a range [lo, hi] with 0 <= lo <= hi, hi > 0",
            format!("{:?}", self.duration_s.range()),
        );
    }
}

impl Validate for GoalSpec {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            !self.blocks.is_empty(),
            "blocks",
            "at least one goal block",
            "[]",
        );
        let unique: BTreeSet<_> = self.blocks.iter().collect();
        c.check(
            unique.len() == self.blocks.len(),
            "blocks",
            "each block at most once",
            format!("{:?}", self.blocks),
        );
        c.check(
            self.contact_horizon() >= 1,
            "contact_horizon",
            "at least 1 switch",
            self.contact_horizon(),
        );
    }
}

impl Validate for NetworkSection {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            !self.hidden.is_empty(),
            "hidden",
            "at least one hidden layer",
            "[]",
        );
        c.check(
            self.hidden.iter().all(|w| *w > 0),
            "hidden",
            "layer widths > 0",
            format!("{:?}", self.hidden),
        );
    }
}

impl Validate for TrainSection {
    fn validate(&self, c: &mut Checker<'_>) {
        c.positive("lr", self.lr);
        c.check(
            self.batch_size >= 1,
            "batch_size",
            "at least 1",
            self.batch_size,
        );
        c.check(self.epochs >= 1, "epochs", "at least 1 epoch", self.epochs);
        c.non_negative("weight_decay", self.weight_decay);
        c.check(
            (0.0..1.0).contains(&self.dropout),
            "dropout",
            "a probability in [0, 1)",
            self.dropout,
        );
        c.check(
            (0.0..1.0).contains(&self.val_fraction),
            "val_fraction",
            "a fraction in [0, 1)",
            self.val_fraction,
        );
        if let Some(p) = self.early_stopping_patience {
            c.check(p >= 1, "early_stopping_patience", "at least 1 epoch", p);
        }
        match self.keep_weights {
            KeepWeights::Ema(d) => {
                c.check(
                    d > 0.0 && d < 1.0,
                    "keep_weights",
                    "an ema decay in (0, 1)",
                    d,
                );
            }
            KeepWeights::BestValidation => c.check(
                self.val_fraction > 0.0,
                "keep_weights",
                "val_fraction > 0 for best_validation",
                format_args!("val_fraction = {}", self.val_fraction),
            ),
            KeepWeights::Last => {}
        }
    }
}

impl Validate for Sweep {
    fn validate(&self, c: &mut Checker<'_>) {
        match self {
            Sweep::List(v) => {
                c.check(!v.is_empty(), "", "at least one value", "[]");
                c.check(
                    v.iter().all(|x| x.is_finite()),
                    "",
                    "finite values",
                    format!("{v:?}"),
                );
            }
            Sweep::Range { from, to, step } => {
                c.positive("step", *step);
                c.check(from <= to, "to", format!("a value >= from ({from})"), to);
                if *step > 0.0 && from <= to {
                    let n = (to - from) / step;
                    c.check(
                        n <= 1e6,
                        "step",
                        "at most a million grid points",
                        format!("{:.0} points", n + 1.0),
                    );
                }
            }
        }
    }
}

impl Validate for EvalGrid {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            is_identifier(&self.name),
            "name",
            "a grid name of letters, digits, `_` or `-`",
            format!("{:?}", self.name),
        );
        c.check(!self.gaits.is_empty(), "gaits", "at least one gait", "[]");
        for (key, axis) in [
            ("vx", &self.vx),
            ("vy", &self.vy),
            ("speed", &self.speed),
            ("direction_deg", &self.direction_deg),
        ] {
            if let Some(sweep) = axis {
                sweep.validate(&mut c.at(key));
            }
        }
        if self.is_polar() {
            // Point at the cartesian key: it is the one to delete or to move to another grid.
            for (key, axis) in [("vx", &self.vx), ("vy", &self.vy)] {
                c.check(
                    axis.is_none(),
                    key,
                    "either `vx`/`vy` or `speed`/`direction_deg` in one grid, not both",
                    format!("`{key}` next to `speed`/`direction_deg`"),
                );
            }
            // Reported at the key that is there: the missing one has no line to point at.
            for (key, given, other, other_given) in [
                (
                    "direction_deg",
                    self.direction_deg.is_some(),
                    "speed",
                    self.speed.is_some(),
                ),
                (
                    "speed",
                    self.speed.is_some(),
                    "direction_deg",
                    self.direction_deg.is_some(),
                ),
            ] {
                c.check(
                    !given || other_given,
                    key,
                    format!("`{other}` as well (a polar grid needs `speed` and `direction_deg`)"),
                    format!("`{key}` without `{other}`"),
                );
            }
            if let Some(speed) = &self.speed {
                let v = speed.values();
                c.check(
                    v.iter().all(|s| *s >= 0.0),
                    "speed",
                    "speeds >= 0 m/s (a direction gives the sign)",
                    format!("{v:?}"),
                );
            }
        }
        c.positive("duration_s", self.duration_s);
        c.check(
            self.episodes_per_cell >= 1,
            "episodes_per_cell",
            "at least 1",
            self.episodes_per_cell,
        );
        let episodes = self.episode_count();
        c.check(
            self.shards >= 1 && self.shards as usize <= episodes.max(1),
            "shards",
            format!("from 1 to the grid's {episodes} episodes"),
            self.shards,
        );
        if let Some(p) = &self.pushes {
            p.validate(&mut c.at("pushes"));
        }
    }
}

impl Validate for PlotSection {
    fn validate(&self, c: &mut Checker<'_>) {
        c.check(
            !self.formats.is_empty(),
            "formats",
            "at least one format",
            "[]",
        );
        c.check(self.dpi >= 10, "dpi", "at least 10 dpi", self.dpi);
        c.check(
            self.size[0] >= 100 && self.size[1] >= 100,
            "size",
            "at least [100, 100] pixels",
            format!("{:?}", self.size),
        );
    }
}
