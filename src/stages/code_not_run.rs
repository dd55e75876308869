//! Code a stage instance never runs: the branches of the crate that only one value of an
//! experiment's choice executes (the Go2 MPC or the Bolt stepper, rapier or the native
//! dynamics). A stage leaves the branches its experiment does not take out of its key, so an
//! edit to the Bolt expert does not rekey Go2's stages, and a native-backend edit does not
//! rekey a rapier experiment.
//!
//! Leaving code out of a key is only sound if that code cannot run. The table below says, for
//! each branch, which files may name it: the dispatch points that branch on the choice. The
//! test `only_the_dispatch_points_name_a_branch` checks that no other file of the crate names
//! a branch's files, so a new direct call into one fails CI instead of making keys lie.

use crate::config::schema::{ExpertKind, ExpertSection, PhysicsBackend, SimSection};

/// Source files that run only under one value of an experiment choice.
#[derive(Debug, Clone, Copy)]
pub struct CodeBranch {
    /// The choice and its value, as the experiment writes it.
    pub when: &'static str,
    /// Its files (paths relative to `src/`) or module subtrees (`"expert/biped"`).
    pub modules: &'static [&'static str],
    /// The only other files allowed to name it (a path to one of its items or modules): they
    /// dispatch on the choice. Declaring it (`mod native;`) and passing through its parent
    /// module are not naming it.
    pub named_by: &'static [&'static str],
}

/// The Go2 convex MPC: runs only when `[expert] kind = "quadruped_mpc"`.
pub const QUADRUPED_EXPERT: CodeBranch = CodeBranch {
    when: "expert.kind = \"quadruped_mpc\"",
    modules: &["expert/quadruped"],
    named_by: &["expert/build.rs", "eval/goal_planner.rs"],
};

/// The Bolt DCM stepper: runs only when `[expert] kind = "biped_dcm"`.
pub const BIPED_EXPERT: CodeBranch = CodeBranch {
    when: "expert.kind = \"biped_dcm\"",
    modules: &["expert/biped"],
    named_by: &[
        "expert/build.rs",
        "eval/goal_planner.rs",
        // `ExpertSnapshot::Biped` holds the stepper's state; only a biped expert makes one.
        "expert/snapshot.rs",
    ],
};

/// rapier3d behind `sim::Simulator`: runs only when `[sim] backend = "rapier"`.
pub const RAPIER_BACKEND: CodeBranch = CodeBranch {
    when: "sim.backend = \"rapier\"",
    modules: &[
        "sim/rapier_backend.rs",
        "sim/world.rs",
        "sim/contact.rs",
        "sim/convert.rs",
    ],
    named_by: &["sim/backend.rs"],
};

/// The project's own dynamics: runs only when `[sim] backend = "native"`.
pub const NATIVE_BACKEND: CodeBranch = CodeBranch {
    when: "sim.backend = \"native\"",
    modules: &["sim/native"],
    named_by: &["sim/backend.rs"],
};

/// Every branch of the table.
pub const BRANCHES: [CodeBranch; 4] = [
    QUADRUPED_EXPERT,
    BIPED_EXPERT,
    RAPIER_BACKEND,
    NATIVE_BACKEND,
];

/// The modules a stage that runs `expert` in `sim` never runs, for [`crate::engine::Stage`]'s
/// `modules_not_run`.
pub fn code_not_run(expert: &ExpertSection, sim: &SimSection) -> Vec<String> {
    let expert_branch = match expert.kind {
        ExpertKind::QuadrupedMpc => BIPED_EXPERT,
        ExpertKind::BipedDcm => QUADRUPED_EXPERT,
    };
    let backend_branch = match sim.backend {
        PhysicsBackend::Rapier => NATIVE_BACKEND,
        PhysicsBackend::Native => RAPIER_BACKEND,
    };
    [expert_branch, backend_branch]
        .iter()
        .flat_map(|b| b.modules.iter().map(|m| m.to_string()))
        .collect()
}

/// Every branch's modules: what a stage that runs neither an expert nor a simulator (train,
/// plot) leaves out, though it reaches them through shared types (`sim::RobotState` in the
/// dataset rows, `collect::DATASET_DIR`).
pub fn no_expert_no_physics() -> Vec<String> {
    BRANCHES
        .iter()
        .flat_map(|b| b.modules.iter().map(|m| m.to_string()))
        .collect()
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use super::*;
    use crate::engine::code_inputs::CodeInputs;

    #[test]
    fn only_the_dispatch_points_name_a_branch() {
        let graph = CodeInputs::embedded().graph();
        // Keys are computed from what stages reach; the CLI may name anything.
        let staged = graph.closure(&["stages"]);
        for branch in BRANCHES {
            let files: BTreeSet<String> = branch
                .modules
                .iter()
                .flat_map(|m| {
                    let f = graph.files_of(m);
                    assert!(!f.is_empty(), "{}: `{m}` has no source files", branch.when);
                    f
                })
                .collect();
            let mut naming: BTreeSet<&str> = BTreeSet::new();
            for (file, node) in graph.files() {
                if files.contains(file)
                    || !staged.contains(file)
                    || !node.named.iter().any(|d| files.contains(d))
                {
                    continue;
                }
                naming.insert(file);
                assert!(
                    branch.named_by.contains(&file.as_str()),
                    "src/{file} names code that runs only when {} ({:?}), but it is not one of \
                     that branch's dispatch points {:?}: call it through them, or make {file} \
                     dispatch on the choice and add it (stages/code_not_run.rs)",
                    branch.when,
                    node.named.intersection(&files).collect::<Vec<_>>(),
                    branch.named_by,
                );
            }
            // A dispatch point that no longer names the branch is a stale entry.
            for d in branch.named_by {
                assert!(
                    naming.contains(d),
                    "{}: src/{d} is listed as a dispatch point but names none of {files:?}",
                    branch.when
                );
            }
        }
    }

    #[test]
    fn a_stage_leaves_out_the_branches_its_experiment_does_not_take() {
        let mut expert: ExpertSection = toml::from_str("kind = \"biped_dcm\"").unwrap();
        let mut sim: SimSection = toml::from_str("backend = \"rapier\"").unwrap();
        assert_eq!(
            code_not_run(&expert, &sim),
            ["expert/quadruped", "sim/native"]
        );
        expert.kind = ExpertKind::QuadrupedMpc;
        sim.backend = PhysicsBackend::Native;
        let not_run = code_not_run(&expert, &sim);
        assert!(not_run.contains(&"expert/biped".to_string()));
        assert!(not_run.contains(&"sim/rapier_backend.rs".to_string()));
        assert!(!not_run.iter().any(|m| m.starts_with("sim/native")));
    }
}
