//! `--sweep KEY=V1,V2,...` (Hydra's multirun): the cartesian product of the swept values, each
//! combination a variant of the experiment (its own `--set` overrides), all merged into one DAG
//! in which instances whose keys coincide across variants are one instance and run once.
//!
//! Each variant's view is `results/<name>~<variant>/` (e.g. `smoke~train.epochs=2`), beside
//! the plain experiment's `results/<name>/`, which a plain run replaces whole.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::engine::{Experiment, Graph, Pipeline, StageInstance};

use super::CliError;

/// One combination of swept values.
pub struct Variant {
    /// Folder-safe name, e.g. `train.lr=1e-4_network.hidden=256-256`, or the experiment's
    /// name when it is one of several experiments run together.
    pub name: String,
    /// The experiment file it was loaded from.
    pub file: PathBuf,
    /// Its view and index name: `<experiment>~<variant>`, or the experiment's own name.
    pub view: String,
    /// Its `--set` overrides (after the run's own).
    pub sets: Vec<String>,
    /// The experiment resolved with them.
    pub experiment: Experiment,
}

impl Variant {
    /// The experiment name its view and index use.
    pub fn view_name(&self) -> String {
        self.view.clone()
    }
}

/// Splits `1e-4,4e-4` or `[256,256],[512,512,512]` at the commas outside brackets, braces and
/// quotes.
pub fn split_values(values: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quote) = (Vec::new(), String::new(), 0i32, None);
    for c in values.chars() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(std::mem::take(&mut cur).trim().to_string());
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    out.push(cur.trim().to_string());
    out
}

/// Parses one `--sweep KEY=V1,V2` into the key and its values.
pub fn parse_sweep(arg: &str) -> Result<(String, Vec<String>), CliError> {
    let bad =
        |why: &str| CliError::Input(format!("--sweep `{arg}`: {why} (expected KEY=V1,V2,...)"));
    let (key, values) = arg.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(bad("no key"));
    }
    let values = split_values(values);
    if values.iter().any(String::is_empty) {
        return Err(bad("an empty value"));
    }
    Ok((key.to_string(), values))
}

fn folder_safe(value: &str) -> String {
    value
        .chars()
        .filter_map(|c| match c {
            ',' => Some('-'),
            c if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+' | '_') => Some(c),
            _ => None,
        })
        .collect()
}

/// Every combination of the swept values (later `--sweep` varies fastest), each resolved with
/// the run's own `sets` first.
pub fn variants(
    file: &Path,
    sets: &[String],
    sweeps: &[String],
    pipeline: &Pipeline,
) -> Result<Vec<Variant>, CliError> {
    let axes = sweeps
        .iter()
        .map(|s| parse_sweep(s))
        .collect::<Result<Vec<_>, _>>()?;
    let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for (key, values) in &axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((key.clone(), v.clone()));
                    c
                })
            })
            .collect();
    }
    combos
        .into_iter()
        .map(|combo| {
            let name = combo
                .iter()
                .map(|(k, v)| format!("{k}={}", folder_safe(v)))
                .collect::<Vec<_>>()
                .join("_");
            let mut all = sets.to_vec();
            all.extend(combo.iter().map(|(k, v)| format!("{k}={v}")));
            let experiment = Experiment::load(file, &all, pipeline)?;
            Ok(Variant {
                view: format!("{}~{name}", experiment.name()),
                name,
                file: file.to_path_buf(),
                sets: all,
                experiment,
            })
        })
        .collect()
}

/// Several experiment files run as one DAG (`run A.toml B.toml`), each swept by `sweeps`:
/// with one file, its sweep variants; with several, each file's variants named after its
/// experiment (`<experiment>` unswept, `<experiment>~<variant>` swept), views likewise.
pub fn experiments(
    files: &[PathBuf],
    sets: &[String],
    sweeps: &[String],
    pipeline: &Pipeline,
) -> Result<Vec<Variant>, CliError> {
    if let [file] = files {
        return variants(file, sets, sweeps, pipeline);
    }
    let mut out: Vec<Variant> = Vec::new();
    for file in files {
        let found = if sweeps.is_empty() {
            let experiment = Experiment::load(file, sets, pipeline)?;
            let name = experiment.name().to_string();
            vec![Variant {
                name: name.clone(),
                file: file.clone(),
                view: name,
                sets: sets.to_vec(),
                experiment,
            }]
        } else {
            variants(file, sets, sweeps, pipeline)?
                .into_iter()
                .map(|v| Variant {
                    name: v.view.clone(),
                    ..v
                })
                .collect()
        };
        for v in found {
            if let Some(other) = out.iter().find(|o| o.view == v.view) {
                return Err(CliError::Input(format!(
                    "{} and {} both name experiment `{}`: their views would overwrite each other",
                    other.file.display(),
                    v.file.display(),
                    v.view
                )));
            }
            out.push(v);
        }
    }
    Ok(out)
}

/// One graph of every variant's instances and where each came from.
pub struct Merged {
    /// Instances shared by all variants (same key) under their own id, others as
    /// `<variant>/<id>`; instances with equal keys appear once.
    pub graph: Graph,
    /// Merged id -> (index of the first variant that has it, its id in that variant).
    pub origin: HashMap<String, (usize, String)>,
}

/// Merges the variants' graphs by key.
pub fn merged_graph(variants: &[Variant]) -> Result<Merged, CliError> {
    let mut sharing: HashMap<(&str, &str), usize> = HashMap::new();
    for v in variants {
        for n in v.experiment.graph.nodes() {
            *sharing.entry((n.stage(), n.key.as_str())).or_default() += 1;
        }
    }
    let mut merged_id: HashMap<(&str, &str), String> = HashMap::new();
    let mut instances: Vec<StageInstance> = Vec::new();
    let mut origin = HashMap::new();
    for (vi, v) in variants.iter().enumerate() {
        let nodes = v.experiment.graph.nodes();
        for n in nodes {
            let k = (n.stage(), n.key.as_str());
            if merged_id.contains_key(&k) {
                continue;
            }
            let id = if sharing[&k] == variants.len() {
                n.id().to_string()
            } else {
                format!("{}/{}", v.name, n.id())
            };
            let upstream = n
                .upstream
                .iter()
                .filter_map(|&u| merged_id.get(&(nodes[u].stage(), nodes[u].key.as_str())))
                .cloned()
                .collect();
            instances.push(StageInstance {
                id: id.clone(),
                stage: n.instance.stage.clone(),
                upstream,
                seed: n.instance.seed,
            });
            origin.insert(id.clone(), (vi, n.id().to_string()));
            merged_id.insert(k, id);
        }
    }
    Ok(Merged {
        graph: Graph::new(instances)?,
        origin,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_at_top_level_commas_only() {
        assert_eq!(split_values("1e-4,4e-4"), ["1e-4", "4e-4"]);
        assert_eq!(
            split_values("[256,256],[512,512,512]"),
            ["[256,256]", "[512,512,512]"]
        );
        assert_eq!(split_values("\"a,b\",c"), ["\"a,b\"", "c"]);
        assert_eq!(folder_safe("[256,256]"), "256-256");
        assert!(parse_sweep("train.lr").is_err());
        assert!(parse_sweep("train.lr=1,").is_err());
    }
}
