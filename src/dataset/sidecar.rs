//! `dataset.json`: the self-description written next to the parquet file.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{ColumnSpec, DatasetError, DatasetSchema, SchemaSpec};

/// File name of the table inside a dataset directory.
pub const PARQUET_FILE: &str = "samples.parquet";
/// File name of the sidecar inside a dataset directory.
pub const SIDECAR_FILE: &str = "dataset.json";
/// Format tag of the sidecar.
pub const FORMAT: &str = "gaitlab-dataset";
/// Format version; bumped when the column layout changes.
pub const FORMAT_VERSION: u32 = 1;

/// Contents of `dataset.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetSidecar {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`FORMAT_VERSION`] at write time.
    pub version: u32,
    /// The table's file name, relative to the sidecar.
    pub parquet: String,
    /// Number of rows.
    pub rows: u64,
    /// Number of distinct rollouts.
    pub rollouts: u64,
    /// Robot, joints, feet, gaits, goal blocks and PD gains.
    pub spec: SchemaSpec,
    /// Every column with dtype, unit, frame, role and scaling, in file order.
    pub columns: Vec<ColumnSpec>,
    /// Free-form facts from the producer (collect settings, discard counts, ...).
    pub attributes: BTreeMap<String, serde_json::Value>,
}

impl DatasetSidecar {
    /// The sidecar for a table with `rows` rows and `rollouts` rollouts.
    pub fn new(
        schema: &DatasetSchema,
        rows: u64,
        rollouts: u64,
        attributes: BTreeMap<String, serde_json::Value>,
    ) -> Self {
        Self {
            format: FORMAT.to_string(),
            version: FORMAT_VERSION,
            parquet: PARQUET_FILE.to_string(),
            rows,
            rollouts,
            spec: schema.spec().clone(),
            columns: schema.columns().to_vec(),
            attributes,
        }
    }

    /// Reads and checks `path`: format tag, version, and that the stored columns are what the
    /// stored spec builds.
    pub fn read(path: &Path) -> Result<(Self, DatasetSchema), DatasetError> {
        let text = std::fs::read_to_string(path).map_err(|e| DatasetError::io(path, e))?;
        let sidecar: DatasetSidecar =
            serde_json::from_str(&text).map_err(|source| DatasetError::Json {
                path: path.to_path_buf(),
                source,
            })?;
        if sidecar.format != FORMAT || sidecar.version != FORMAT_VERSION {
            return Err(DatasetError::Format {
                path: path.to_path_buf(),
                expected: format!("{FORMAT} v{FORMAT_VERSION}"),
                got: format!("{} v{}", sidecar.format, sidecar.version),
            });
        }
        let schema = DatasetSchema::new(sidecar.spec.clone())?;
        if schema.columns() != sidecar.columns.as_slice() {
            let detail = first_difference(schema.columns(), &sidecar.columns);
            return Err(DatasetError::SchemaMismatch {
                path: path.to_path_buf(),
                detail: format!("sidecar columns differ from its spec: {detail}"),
            });
        }
        Ok((sidecar, schema))
    }

    /// Pretty JSON (deterministic: struct order and sorted attributes).
    pub fn to_json(&self) -> String {
        // Serialising plain data with string keys cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

fn first_difference(a: &[ColumnSpec], b: &[ColumnSpec]) -> String {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if x != y {
            return format!("column {i} `{}`: expected {x:?}, found {y:?}", x.name);
        }
    }
    format!("{} columns expected, {} found", a.len(), b.len())
}
