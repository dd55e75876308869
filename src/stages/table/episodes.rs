//! The per-episode table the eval stage writes (`episodes.parquet`), one row per closed-loop
//! episode: its row type, its one writer and its validating reader (eval reads the expert's
//! table through it too).

use std::cmp::Ordering;
use std::path::Path;

use super::frame::{Table, Values};
use super::TableError;

/// File name of the eval stage's episode table inside its output folder.
pub const EPISODES_FILE: &str = "episodes.parquet";

/// Tolerance of the survival test `t_surv >= t_max - SURVIVAL_TOL`.
pub const SURVIVAL_TOL: f64 = 1e-9;

/// One closed-loop episode (one row of `episodes.parquet`).
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// Eval grid name.
    pub grid: String,
    /// Goal name, or `"expert"`.
    pub policy: String,
    /// Training seed (0 for the expert).
    pub seed: u64,
    /// DAgger round of the policy (0: behaviour cloning, and the expert).
    pub round: u32,
    /// Gait at the start of the episode.
    pub gait: String,
    /// Commanded forward velocity, m/s.
    pub vx: f64,
    /// Commanded lateral velocity, m/s.
    pub vy: f64,
    /// Index within the cell.
    pub episode: u32,
    /// Command inside the training range.
    pub in_distribution: bool,
    /// Gait switches happened.
    pub switching: bool,
    /// Survival time, s.
    pub t_surv: f64,
    /// Episode length, s.
    pub t_max: f64,
    /// Termination reason, empty if it survived.
    pub termination: String,
    /// Mean achieved forward velocity of this controller, m/s.
    pub v_policy_x: f64,
    /// Mean achieved lateral velocity of this controller, m/s.
    pub v_policy_y: f64,
    /// The expert's mean forward velocity on the same command, m/s.
    pub v_expert_x: f64,
    /// The expert's mean lateral velocity on the same command, m/s.
    pub v_expert_y: f64,
    /// ε = ‖v̄_expert − v̄_policy‖ / max(T_surv/T_max, 0.1).
    pub scaled_error: f64,
    /// Commanded speed ‖(vx, vy)‖, m/s.
    pub cmd_speed: f64,
    /// Commanded direction, degrees counter-clockwise from +x (as the grid named it).
    pub cmd_direction_deg: f64,
    /// The episode's gait switches as `gaitlab episode --switch` takes them (`t:gait,t:gait`;
    /// empty without switches), so a failure replays from its row.
    pub switches: String,
    /// The episode's pushes as `gaitlab episode --push` items (`link:t:fx,fy,fz:duration`),
    /// separated by spaces; empty without pushes.
    pub pushes: String,
    /// The DAgger baseline's episode (`[dagger] bc_baseline`; `round` is the round whose label
    /// count its policy matches).
    pub bc_baseline: bool,
}

impl Episode {
    /// Whether the episode lasted its full length.
    pub fn survived(&self) -> bool {
        self.t_surv >= self.t_max - SURVIVAL_TOL
    }

    /// Display order: grid, policy, seed, gait, vx, vy, episode.
    pub fn order(&self, o: &Self) -> Ordering {
        self.grid
            .cmp(&o.grid)
            .then_with(|| self.policy.cmp(&o.policy))
            .then_with(|| self.seed.cmp(&o.seed))
            .then_with(|| self.round.cmp(&o.round))
            .then_with(|| self.gait.cmp(&o.gait))
            .then_with(|| self.vx.total_cmp(&o.vx))
            .then_with(|| self.vy.total_cmp(&o.vy))
            .then_with(|| self.episode.cmp(&o.episode))
    }
}

/// Reads `episodes.parquet` of one eval output folder.
pub fn load_episodes(dir: &Path) -> Result<Vec<Episode>, TableError> {
    let path = dir.join(EPISODES_FILE);
    read_episode_table(&path)
}

/// Reads and validates one episode table.
pub fn read_episode_table(path: &Path) -> Result<Vec<Episode>, TableError> {
    let t = Table::read_parquet(path)?;
    let grid = t.strings("grid")?;
    let policy = t.strings("policy")?;
    let seed = t.unsigned("seed")?;
    let gait = t.strings("gait")?;
    let vx = t.floats("vx")?;
    let vy = t.floats("vy")?;
    let episode = t.unsigned("episode")?;
    let in_distribution = t.bools("in_distribution")?;
    let switching = t.bools("switching")?;
    let t_surv = t.floats("t_surv")?;
    let t_max = t.floats("t_max")?;
    let termination = t.strings_or_empty("termination")?;
    let v_policy_x = t.floats("v_policy_x")?;
    let v_policy_y = t.floats("v_policy_y")?;
    let v_expert_x = t.floats("v_expert_x")?;
    let v_expert_y = t.floats("v_expert_y")?;
    let scaled_error = t.floats("scaled_error")?;
    // Tables written before DAgger existed have behaviour-cloning policies only.
    let round = if t.has_column("round") {
        t.unsigned("round")?
    } else {
        vec![0; t.height()]
    };
    // Tables written before polar grids existed lack the command's polar form: derive it.
    let (cmd_speed, cmd_direction_deg) = if t.has_column("cmd_speed") {
        (t.floats("cmd_speed")?, t.floats("cmd_direction_deg")?)
    } else {
        vx.iter()
            .zip(&vy)
            .map(|(x, y)| crate::eval::command_polar::polar_of(*x, *y))
            .unzip()
    };
    // Tables written before the schedules were recorded replay nothing.
    let schedule = |name: &str| -> Result<Vec<String>, TableError> {
        if t.has_column(name) {
            t.strings_or_empty(name)
        } else {
            Ok(vec![String::new(); t.height()])
        }
    };
    let switches = schedule("switches")?;
    let pushes = schedule("pushes")?;
    // Tables written before the DAgger baseline existed have none.
    let bc_baseline = if t.has_column("bc_baseline") {
        t.bools("bc_baseline")?
    } else {
        vec![false; t.height()]
    };
    let bad = |row: usize, column: &str, message: String| t.bad_value(row, column, message);
    let mut out = Vec::with_capacity(t.height());
    for i in 0..t.height() {
        for (name, v) in [("vx", vx[i]), ("vy", vy[i])] {
            if !v.is_finite() {
                return Err(bad(
                    i,
                    name,
                    format!("commanded velocity must be finite, got {v}"),
                ));
            }
        }
        if !(t_max[i].is_finite() && t_max[i] > 0.0) {
            return Err(bad(i, "t_max", format!("must be > 0, got {}", t_max[i])));
        }
        if !(t_surv[i].is_finite() && t_surv[i] >= 0.0) {
            return Err(bad(i, "t_surv", format!("must be >= 0, got {}", t_surv[i])));
        }
        let ep = u32::try_from(episode[i])
            .map_err(|_| bad(i, "episode", format!("{} does not fit u32", episode[i])))?;
        out.push(Episode {
            grid: grid[i].clone(),
            policy: policy[i].clone(),
            seed: seed[i],
            round: u32::try_from(round[i])
                .map_err(|_| bad(i, "round", format!("{} does not fit u32", round[i])))?,
            gait: gait[i].clone(),
            vx: vx[i],
            vy: vy[i],
            episode: ep,
            in_distribution: in_distribution[i],
            switching: switching[i],
            t_surv: t_surv[i],
            t_max: t_max[i],
            termination: termination[i].clone(),
            v_policy_x: v_policy_x[i],
            v_policy_y: v_policy_y[i],
            v_expert_x: v_expert_x[i],
            v_expert_y: v_expert_y[i],
            scaled_error: scaled_error[i],
            cmd_speed: cmd_speed[i],
            cmd_direction_deg: cmd_direction_deg[i],
            switches: switches[i].clone(),
            pushes: pushes[i].clone(),
            bc_baseline: bc_baseline[i],
        });
    }
    Ok(out)
}

/// The episodes as a table with the eval stage's column names and types, in field order.
pub fn episodes_table(episodes: &[Episode]) -> Table {
    let s =
        |f: fn(&Episode) -> &str| Values::Str(episodes.iter().map(|e| f(e).to_string()).collect());
    let f = |f: fn(&Episode) -> f64| Values::F64(episodes.iter().map(f).collect());
    let b = |f: fn(&Episode) -> bool| Values::Bool(episodes.iter().map(f).collect());
    Table::new()
        .column("grid", s(|e| &e.grid))
        .column("policy", s(|e| &e.policy))
        .column(
            "seed",
            Values::U64(episodes.iter().map(|e| e.seed).collect()),
        )
        .column(
            "round",
            Values::U32(episodes.iter().map(|e| e.round).collect()),
        )
        .column("gait", s(|e| &e.gait))
        .column("vx", f(|e| e.vx))
        .column("vy", f(|e| e.vy))
        .column(
            "episode",
            Values::U32(episodes.iter().map(|e| e.episode).collect()),
        )
        .column("in_distribution", b(|e| e.in_distribution))
        .column("switching", b(|e| e.switching))
        .column("t_surv", f(|e| e.t_surv))
        .column("t_max", f(|e| e.t_max))
        .column("termination", s(|e| &e.termination))
        .column("v_policy_x", f(|e| e.v_policy_x))
        .column("v_policy_y", f(|e| e.v_policy_y))
        .column("v_expert_x", f(|e| e.v_expert_x))
        .column("v_expert_y", f(|e| e.v_expert_y))
        .column("scaled_error", f(|e| e.scaled_error))
        .column("cmd_speed", f(|e| e.cmd_speed))
        .column("cmd_direction_deg", f(|e| e.cmd_direction_deg))
        .column("switches", s(|e| &e.switches))
        .column("pushes", s(|e| &e.pushes))
        .column("bc_baseline", b(|e| e.bc_baseline))
}
