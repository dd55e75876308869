//! Display names and fixed colours of the evaluated controllers, derived from their goal blocks,
//! so a policy looks the same in every figure and table.

use std::collections::BTreeMap;

use crate::goal::{GoalBlock, GoalSpec};

/// Policy name the eval stage uses for the MPC expert (the reference).
pub const EXPERT: &str = "expert";

/// The contact block as the report compares blocks: by kind, whatever its horizon.
pub const CONTACT: GoalBlock = GoalBlock::Contact { horizon: 1 };

/// Palette index of the expert (grey in Tableau 10).
const EXPERT_COLOR: usize = 9;

/// How one controller is shown.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyStyle {
    /// Name as in the tables (the goal name, or `"expert"`).
    pub name: String,
    /// Label in figures and the report (e.g. "Vel.+Gait+Con.").
    pub label: String,
    /// Palette index.
    pub color: usize,
    /// Goal blocks; empty for the expert and for names not in `[goals]`.
    pub blocks: Vec<GoalBlock>,
}

/// The paper's label of a goal representation: its blocks joined by `+`, in the listed order.
/// The paper's Vel.+Gait carries the gait phase, so `phase` next to `velocity` and `gait` is
/// not spelled out.
pub fn blocks_label(spec: &GoalSpec) -> String {
    let implicit_phase = spec.has(GoalBlock::Velocity) && spec.has(GoalBlock::Gait);
    let parts: Vec<&str> = spec
        .blocks
        .iter()
        .filter(|b| !(implicit_phase && is_phase(b)))
        .map(|b| match b {
            // Both contact goals are the paper's Con.: the quadruped's per-foot switches and
            // the biped's next touchdown (in either frame).
            GoalBlock::Contact { .. }
            | GoalBlock::NextTouchdown
            | GoalBlock::NextTouchdownHeading => "Con.",
            GoalBlock::Velocity => "Vel.",
            GoalBlock::Gait => "Gait",
            GoalBlock::Phase => "Phase",
            GoalBlock::PhaseCycle => "Phase(sin,cos)",
        })
        .collect();
    let mut label = parts.join("+");
    if spec.contact_horizon() != 1 && spec.has(CONTACT) {
        label.push_str(&format!(" (K={})", spec.contact_horizon()));
    }
    label
}

/// Either encoding of the gait phase.
fn is_phase(b: &GoalBlock) -> bool {
    matches!(b, GoalBlock::Phase | GoalBlock::PhaseCycle)
}

/// Whether `spec` has exactly the blocks of `want` (any order), `phase` aside: the paper's
/// velocity-conditioned representations carry the phase with them. `next_touchdown` (either
/// frame) counts as `contact` (the biped's form of the contact goal), at any horizon.
pub fn has_blocks(spec: &[GoalBlock], want: &[GoalBlock]) -> bool {
    let strip = |v: &[GoalBlock]| -> Vec<GoalBlock> {
        v.iter()
            .copied()
            .filter(|b| !is_phase(b) || v.len() == 1)
            .map(|b| match b {
                GoalBlock::Contact { .. }
                | GoalBlock::NextTouchdown
                | GoalBlock::NextTouchdownHeading => CONTACT,
                b => b,
            })
            .collect()
    };
    let mut a = strip(spec);
    let mut b = strip(want);
    a.sort();
    a.dedup();
    b.sort();
    b.dedup();
    a == b
}

/// The paper's colours as palette indices: Con. blue, Vel.+Gait orange, Vel.+Gait+Con. red,
/// Con.+Gait teal, and the biped's Vel.+Con. yellow (Fig. 5; palette 4 is green, the polar
/// plot's commanded reference).
const PRESET_COLORS: [(&[GoalBlock], usize); 5] = [
    (&[CONTACT], 0),
    (&[GoalBlock::Velocity, GoalBlock::Gait], 1),
    (&[GoalBlock::Velocity, GoalBlock::Gait, CONTACT], 2),
    (&[CONTACT, GoalBlock::Gait], 3),
    (&[GoalBlock::Velocity, CONTACT], 5),
];

/// Styles of every configured policy plus the expert, in display order (expert first, then
/// `[goals]` in name order).
#[derive(Debug, Clone)]
pub struct PolicyCatalog {
    styles: Vec<PolicyStyle>,
}

impl PolicyCatalog {
    /// Builds the catalog from `[goals]`.
    pub fn new(goals: &BTreeMap<String, GoalSpec>) -> Self {
        let mut styles = vec![PolicyStyle {
            name: EXPERT.to_string(),
            label: "Expert".to_string(),
            color: EXPERT_COLOR,
            blocks: Vec::new(),
        }];
        let labels: Vec<String> = goals.values().map(blocks_label).collect();
        let mut used = [false; 10];
        used[EXPERT_COLOR] = true;
        let mut pending = Vec::new();
        for (i, (name, spec)) in goals.iter().enumerate() {
            // Two goals with the same blocks (an ablation) are told apart by name.
            let unique = labels.iter().filter(|l| **l == labels[i]).count() == 1;
            let label = if unique {
                labels[i].clone()
            } else {
                format!("{} [{name}]", labels[i])
            };
            let preset = PRESET_COLORS
                .iter()
                .find(|(p, _)| has_blocks(&spec.blocks, p))
                .map(|&(_, c)| c)
                .filter(|&c| !used[c]);
            if let Some(c) = preset {
                used[c] = true;
            } else {
                pending.push(styles.len());
            }
            styles.push(PolicyStyle {
                name: name.clone(),
                label,
                color: preset.unwrap_or(usize::MAX),
                blocks: spec.blocks.clone(),
            });
        }
        // Palette green (4) is the polar plot's commanded reference: hand it out last.
        let order: Vec<usize> = (0..used.len()).filter(|&c| c != 4).chain([4]).collect();
        for idx in pending {
            let free = order.iter().copied().find(|&c| !used[c]);
            let c = free.unwrap_or(idx % used.len());
            if let Some(f) = free {
                used[f] = true;
            }
            styles[idx].color = c;
        }
        Self { styles }
    }

    /// The style of `name`; names not in `[goals]` get their name as label and a colour
    /// derived from the name, so it stays fixed across figures.
    pub fn style(&self, name: &str) -> PolicyStyle {
        if let Some(s) = self.styles.iter().find(|s| s.name == name) {
            return s.clone();
        }
        let h = blake3::hash(name.as_bytes());
        PolicyStyle {
            name: name.to_string(),
            label: name.to_string(),
            color: (h.as_bytes()[0] as usize) % 9,
            blocks: Vec::new(),
        }
    }

    /// Orders policy names for display: catalog order first, unknown names after, by name.
    pub fn ordered<'a>(&self, names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
        let mut names: Vec<String> = names.into_iter().map(str::to_string).collect();
        names.sort();
        names.dedup();
        let rank = |n: &str| {
            self.styles
                .iter()
                .position(|s| s.name == n)
                .unwrap_or(usize::MAX)
        };
        names.sort_by(|a, b| rank(a).cmp(&rank(b)).then_with(|| a.cmp(b)));
        names
    }

    /// The configured policy whose goal has exactly `blocks`, preferring `preferred_name`.
    pub fn find_by_blocks(
        &self,
        blocks: &[GoalBlock],
        preferred_name: &str,
    ) -> Option<&PolicyStyle> {
        let matches: Vec<&PolicyStyle> = self
            .styles
            .iter()
            .filter(|s| s.name != EXPERT && has_blocks(&s.blocks, blocks))
            .collect();
        matches
            .iter()
            .find(|s| s.name == preferred_name)
            .or(matches.first())
            .copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A goal of `blocks` whose contact block has `k` switches.
    fn spec(blocks: &[GoalBlock], k: usize) -> GoalSpec {
        let blocks = blocks
            .iter()
            .map(|b| match b {
                GoalBlock::Contact { .. } => GoalBlock::Contact { horizon: k },
                b => *b,
            })
            .collect();
        GoalSpec { blocks }
    }

    #[test]
    fn presets_get_the_paper_labels_and_fixed_colours() {
        use GoalBlock::*;
        let goals = BTreeMap::from([
            (
                "vel_gait_con".to_string(),
                spec(&[Velocity, Gait, CONTACT], 1),
            ),
            ("con".to_string(), spec(&[CONTACT], 1)),
            ("con_k2".to_string(), spec(&[CONTACT], 2)),
            ("wide".to_string(), spec(&[Velocity, Gait], 1)),
        ]);
        let c = PolicyCatalog::new(&goals);
        let s = |n: &str| c.style(n);
        assert_eq!((s("con").label.as_str(), s("con").color), ("Con.", 0));
        assert_eq!(s("vel_gait_con").label, "Vel.+Gait+Con.");
        assert_eq!(s("vel_gait_con").color, 2);
        assert_eq!(
            (s("wide").label.as_str(), s("wide").color),
            ("Vel.+Gait", 1)
        );
        // Same blocks as `con` but K = 2: its own label and a colour no one else has.
        assert_eq!(s("con_k2").label, "Con. (K=2)");
        let colours: Vec<usize> = ["expert", "con", "con_k2", "vel_gait_con", "wide"]
            .iter()
            .map(|n| s(n).color)
            .collect();
        let mut unique = colours.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), colours.len(), "{colours:?}");
        assert_eq!(s("unknown").label, "unknown");
        assert_eq!(s("unknown").color, s("unknown").color);
        assert_eq!(
            c.ordered(["wide", "zzz", "expert", "con"]),
            vec!["expert", "con", "wide", "zzz"]
        );
        assert_eq!(c.find_by_blocks(&[CONTACT], "con").unwrap().name, "con");
        assert_eq!(
            c.find_by_blocks(&[CONTACT, Gait, Velocity], "x")
                .unwrap()
                .name,
            "vel_gait_con"
        );
        assert!(c.find_by_blocks(&[Phase], "phase").is_none());
    }

    #[test]
    fn extra_policies_get_green_last() {
        use GoalBlock::*;
        let goals = BTreeMap::from([
            ("con".to_string(), spec(&[CONTACT], 1)),
            ("vel_gait".to_string(), spec(&[Velocity, Gait, Phase], 1)),
            (
                "vel_gait_con".to_string(),
                spec(&[Velocity, Gait, Phase, CONTACT], 1),
            ),
            ("con_gait".to_string(), spec(&[CONTACT, Gait], 1)),
            ("con_k2".to_string(), spec(&[CONTACT], 2)),
        ]);
        let c = PolicyCatalog::new(&goals);
        // Palette 0-3 are taken by the presets; green (4) is the polar plot's reference.
        assert_eq!(c.style("con_k2").color, 5);
    }

    #[test]
    fn the_biped_policies_get_the_paper_labels_and_distinct_colours() {
        use GoalBlock::*;
        let goals = BTreeMap::from([
            ("con".to_string(), spec(&[NextTouchdown], 1)),
            ("con_gait".to_string(), spec(&[NextTouchdown, Gait], 1)),
            ("vel_gait".to_string(), spec(&[Velocity, Gait, Phase], 1)),
            ("vel_con".to_string(), spec(&[Velocity, NextTouchdown], 1)),
        ]);
        let c = PolicyCatalog::new(&goals);
        let s = |n: &str| c.style(n);
        assert_eq!((s("con").label.as_str(), s("con").color), ("Con.", 0));
        assert_eq!(
            (s("vel_gait").label.as_str(), s("vel_gait").color),
            ("Vel.+Gait", 1)
        );
        assert_eq!(
            (s("con_gait").label.as_str(), s("con_gait").color),
            ("Con.+Gait", 3)
        );
        assert_eq!(
            (s("vel_con").label.as_str(), s("vel_con").color),
            ("Vel.+Con.", 5)
        );
        assert_eq!(c.find_by_blocks(&[CONTACT], "con").unwrap().name, "con");
    }
}
