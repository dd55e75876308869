//! The resolved DAG of stage instances, in topological order, with every key computed up front
//! (so `plan` can tell the truth before anything runs).

use std::collections::HashMap;

use super::code_inputs::CodeInputs;
use super::error::EngineError;
use super::key::{canonicalize, KeyPreimage, UpstreamKey};
use super::stage::StageInstance;

/// A validated stage graph.
pub struct Graph {
    nodes: Vec<Node>,
    index: HashMap<String, usize>,
}

/// One instance with its key.
pub struct Node {
    /// The instance.
    pub instance: StageInstance,
    /// What its key hashes.
    pub preimage: KeyPreimage,
    /// Its key.
    pub key: String,
    /// Indices (into the graph) of its upstream nodes.
    pub upstream: Vec<usize>,
}

impl Node {
    /// Instance id.
    pub fn id(&self) -> &str {
        &self.instance.id
    }
    /// Stage name.
    pub fn stage(&self) -> &str {
        self.instance.stage.name()
    }
}

impl Graph {
    /// Checks ids are unique, upstreams exist and there is no cycle; orders the instances
    /// topologically (stable: factory order among ready instances) and computes their keys.
    pub fn new(instances: Vec<StageInstance>) -> Result<Self, EngineError> {
        Self::with_code(instances, CodeInputs::embedded())
    }

    /// As [`Graph::new`], with the stages' code inputs derived from `code` instead of the
    /// sources this binary was built from.
    pub fn with_code(
        instances: Vec<StageInstance>,
        code: &CodeInputs,
    ) -> Result<Self, EngineError> {
        let mut pos: HashMap<String, usize> = HashMap::new();
        for (i, inst) in instances.iter().enumerate() {
            if inst.id.is_empty() || inst.id.contains(char::is_whitespace) {
                return Err(EngineError::Graph(format!(
                    "stage id `{}` must be non-empty without spaces",
                    inst.id
                )));
            }
            let name = inst.stage.name();
            let safe = !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !safe || name == "index" {
                return Err(EngineError::Graph(format!(
                    "stage name `{name}` of `{}` must be letters, digits, `_` or `-`, and not `index`",
                    inst.id
                )));
            }
            if pos.insert(inst.id.clone(), i).is_some() {
                return Err(EngineError::Graph(format!(
                    "two stages have the id `{}`",
                    inst.id
                )));
            }
        }
        let mut indegree = vec![0usize; instances.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); instances.len()];
        for (i, inst) in instances.iter().enumerate() {
            for up in &inst.upstream {
                let Some(&j) = pos.get(up) else {
                    return Err(EngineError::Graph(format!(
                        "`{}` depends on `{up}`, which is not a stage of this experiment",
                        inst.id
                    )));
                };
                indegree[i] += 1;
                children[j].push(i);
            }
        }
        let mut order = Vec::with_capacity(instances.len());
        let mut ready: std::collections::BTreeSet<usize> =
            (0..instances.len()).filter(|i| indegree[*i] == 0).collect();
        while let Some(&i) = ready.iter().next() {
            ready.remove(&i);
            order.push(i);
            for &c in &children[i] {
                indegree[c] -= 1;
                if indegree[c] == 0 {
                    ready.insert(c);
                }
            }
        }
        if order.len() != instances.len() {
            let stuck: Vec<&str> = (0..instances.len())
                .filter(|i| indegree[*i] > 0)
                .map(|i| instances[i].id.as_str())
                .collect();
            return Err(EngineError::Graph(format!(
                "dependency cycle among {}",
                stuck.join(", ")
            )));
        }

        let mut slots: Vec<Option<StageInstance>> = instances.into_iter().map(Some).collect();
        let mut nodes: Vec<Node> = Vec::with_capacity(order.len());
        let mut index: HashMap<String, usize> = HashMap::new();
        for i in order {
            let Some(instance) = slots[i].take() else {
                continue;
            };
            let upstream: Vec<usize> = instance
                .upstream
                .iter()
                .filter_map(|u| index.get(u).copied())
                .collect();
            let stage = &instance.stage;
            let stage_code = code
                .stage_code(&stage.modules(), &stage.modules_not_run())
                .map_err(|m| EngineError::UnknownModule {
                    instance: instance.id.clone(),
                    module: m,
                })?;
            let preimage = KeyPreimage {
                stage: instance.stage.name().to_string(),
                version: instance.stage.version(),
                params: canonicalize(&instance.stage.params()),
                code: stage_code.files,
                dependencies: stage_code.dependencies,
                toolchain: stage_code.toolchain,
                upstream: upstream
                    .iter()
                    .map(|&u| UpstreamKey {
                        stage: nodes[u].stage().to_string(),
                        key: nodes[u].key.clone(),
                    })
                    .collect(),
                seed: instance.seed,
            };
            let key = preimage.key();
            index.insert(instance.id.clone(), nodes.len());
            nodes.push(Node {
                instance,
                preimage,
                key,
                upstream,
            });
        }
        Ok(Self { nodes, index })
    }

    /// Nodes in topological order.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The node with this id.
    pub fn get(&self, id: &str) -> Option<&Node> {
        self.index.get(id).map(|&i| &self.nodes[i])
    }

    /// Indices of the nodes a selector names: an instance id, a stage name, or an id prefix
    /// (`train/con` selects `train/con/seed0` and `train/con/seed1`). In a run of several
    /// experiments, where ids of unshared stages start with their experiment's name
    /// (`biped_ood_polar/eval/polar/expert`), the id without that name matches too.
    pub fn select(&self, selector: &str) -> Result<Vec<usize>, EngineError> {
        let prefix = format!("{}/", selector.trim_end_matches('/'));
        let names = |id: &str| id == selector || id.starts_with(&prefix);
        let hits: Vec<usize> = (0..self.nodes.len())
            .filter(|&i| {
                let n = &self.nodes[i];
                let unprefixed = match n.id().split_once('/') {
                    Some((first, rest)) if first != n.stage() => Some(rest),
                    _ => None,
                };
                n.stage() == selector || names(n.id()) || unprefixed.is_some_and(names)
            })
            .collect();
        if hits.is_empty() {
            let available: Vec<&str> = self.nodes.iter().map(Node::id).collect();
            return Err(EngineError::UnknownSelector {
                selector: selector.to_string(),
                available: available.join(", "),
            });
        }
        Ok(hits)
    }

    /// The selected nodes and all their ancestors.
    pub fn with_ancestors(&self, selected: &[usize]) -> Vec<bool> {
        let mut keep = vec![false; self.nodes.len()];
        let mut stack: Vec<usize> = selected.to_vec();
        while let Some(i) = stack.pop() {
            if !keep[i] {
                keep[i] = true;
                stack.extend(self.nodes[i].upstream.iter().copied());
            }
        }
        keep
    }
}
