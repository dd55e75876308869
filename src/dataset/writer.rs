//! Column buffers that rows are pushed into, merged across rollouts and written as parquet.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use polars::prelude::{
    BooleanChunked, Column, DataFrame, Float64Chunked, IntoColumn, KeyValueMetadata,
    NewChunkedArray, ParquetCompression, ParquetWriter, PlSmallStr, StringChunked, UInt32Chunked,
};

use super::{ColumnDtype, DatasetError, DatasetSchema, DatasetSidecar, RowValues};
use super::{PARQUET_FILE, SIDECAR_FILE};
use crate::robot::StateLayout;

/// Key of the sidecar JSON in the parquet file's key-value metadata.
const PARQUET_METADATA_KEY: &str = "gaitlab.dataset";

/// Accumulates rows in column buffers (one `Vec` per column, no per-row allocation).
///
/// The collect stage keeps one writer per rollout (or per worker), merges them and finishes
/// once; rows are ordered by rollout id at finish (stable within a rollout), so the file's bytes
/// do not depend on which thread pushed what or on merge order.
#[derive(Debug, Clone)]
pub struct DatasetWriter {
    schema: Arc<DatasetSchema>,
    goal_width: usize,
    rollout: Vec<u32>,
    segment: Vec<u32>,
    gait: Vec<u32>,
    perturbed: Vec<bool>,
    /// F64 columns in schema order: t, base state, q, dq, feet (and the layout's extra state
    /// columns), tau, qpd, goals.
    floats: Vec<Vec<f64>>,
    /// Contact flags per foot.
    contact: Vec<Vec<bool>>,
    rollouts: BTreeSet<u32>,
    last_rollout: Option<u32>,
    attributes: BTreeMap<String, serde_json::Value>,
}

/// What [`DatasetWriter::finish`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenDataset {
    /// The dataset directory.
    pub dir: PathBuf,
    /// Path of the parquet table.
    pub parquet: PathBuf,
    /// Number of rows written.
    pub rows: usize,
    /// Number of distinct rollouts.
    pub rollouts: usize,
    /// Size of the parquet file, bytes.
    pub parquet_bytes: u64,
}

impl DatasetWriter {
    /// An empty writer for `schema`.
    pub fn new(schema: Arc<DatasetSchema>) -> Self {
        Self::with_capacity(schema, 0)
    }

    /// An empty writer with room for `rows` rows.
    pub fn with_capacity(schema: Arc<DatasetSchema>, rows: usize) -> Self {
        let n_float = schema
            .columns()
            .iter()
            .filter(|c| c.dtype == ColumnDtype::F64)
            .count();
        let n_feet = schema.n_feet();
        Self {
            goal_width: schema.goal_width(),
            rollout: Vec::with_capacity(rows),
            segment: Vec::with_capacity(rows),
            gait: Vec::with_capacity(rows),
            perturbed: Vec::with_capacity(rows),
            floats: (0..n_float).map(|_| Vec::with_capacity(rows)).collect(),
            contact: (0..n_feet).map(|_| Vec::with_capacity(rows)).collect(),
            rollouts: BTreeSet::new(),
            last_rollout: None,
            attributes: BTreeMap::new(),
            schema,
        }
    }

    /// The schema rows are pushed against.
    pub fn schema(&self) -> &Arc<DatasetSchema> {
        &self.schema
    }

    /// Rows pushed so far.
    pub fn len(&self) -> usize {
        self.rollout.len()
    }

    /// Whether no row was pushed.
    pub fn is_empty(&self) -> bool {
        self.rollout.is_empty()
    }

    /// Distinct rollout ids pushed so far.
    pub fn rollouts(&self) -> &BTreeSet<u32> {
        &self.rollouts
    }

    /// Records a fact for the sidecar's `attributes` (collect settings, discard counts, ...).
    pub fn set_attribute(&mut self, key: impl Into<String>, value: serde_json::Value) {
        self.attributes.insert(key.into(), value);
    }

    /// Appends one row; `qpd_*` is computed from `tau`, q, q̇ and the schema's gains.
    pub fn push_row(&mut self, row: &RowValues<'_>) -> Result<(), DatasetError> {
        if row.goals.len() != self.goal_width {
            return Err(DatasetError::RowWidth {
                field: "goals",
                expected: self.goal_width,
                got: row.goals.len(),
            });
        }
        row.check(&self.schema)?;
        if self.last_rollout != Some(row.rollout) {
            self.rollouts.insert(row.rollout);
            self.last_rollout = Some(row.rollout);
        }
        self.rollout.push(row.rollout);
        self.segment.push(row.segment);
        // Bounded by the schema's gait count, which fits u32.
        self.gait.push(row.gait as u32);
        self.perturbed.push(row.perturbed);

        let s = row.state;
        let gains = self.schema.gains();
        let mut cols = self.floats.iter_mut();
        let mut put = |v: f64| {
            if let Some(c) = cols.next() {
                c.push(v);
            }
        };
        put(row.t);
        put(s.base_z);
        s.base_quat.iter().for_each(|&v| put(v));
        s.gravity_b.iter().for_each(|&v| put(v));
        s.base_lin_vel_b.iter().for_each(|&v| put(v));
        s.base_ang_vel_b.iter().for_each(|&v| put(v));
        s.q.iter().for_each(|&v| put(v));
        s.dq.iter().for_each(|&v| put(v));
        s.feet_b.iter().flatten().for_each(|&v| put(v));
        if self.schema.state_layout() == StateLayout::BoltHeading {
            s.base_tilt.iter().for_each(|&v| put(v));
            s.feet_h.iter().flatten().for_each(|&v| put(v));
        }
        if self.schema.state_layout() == StateLayout::BoltUpstream {
            s.feet_w.iter().flatten().for_each(|&v| put(v));
        }
        if self.schema.state_layout().is_bolt() {
            s.plan_contact
                .iter()
                .for_each(|&c| put(if c { 1.0 } else { 0.0 }));
        }
        row.tau.iter().for_each(|&v| put(v));
        for (j, &tau) in row.tau.iter().enumerate() {
            put(gains.pd_target(j, s.q[j], s.dq[j], tau));
        }
        row.goals.iter().for_each(|&v| put(v));
        for (c, &flag) in self.contact.iter_mut().zip(&s.contact) {
            c.push(flag);
        }
        Ok(())
    }

    /// Appends every row of `other` (same schema; no rollout may be in both).
    pub fn merge(&mut self, other: DatasetWriter) -> Result<(), DatasetError> {
        if !Arc::ptr_eq(&self.schema, &other.schema) && *self.schema != *other.schema {
            return Err(DatasetError::MergeSchema);
        }
        if let Some(&r) = self.rollouts.intersection(&other.rollouts).next() {
            return Err(DatasetError::DuplicateRollout { rollout: r });
        }
        self.rollout.extend_from_slice(&other.rollout);
        self.segment.extend_from_slice(&other.segment);
        self.gait.extend_from_slice(&other.gait);
        self.perturbed.extend_from_slice(&other.perturbed);
        for (a, b) in self.floats.iter_mut().zip(&other.floats) {
            a.extend_from_slice(b);
        }
        for (a, b) in self.contact.iter_mut().zip(&other.contact) {
            a.extend_from_slice(b);
        }
        self.rollouts.extend(other.rollouts.iter().copied());
        self.last_rollout = None;
        for (k, v) in other.attributes {
            self.attributes.entry(k).or_insert(v);
        }
        Ok(())
    }

    /// Keeps the first `rows` rows in the order the finished file has them (by rollout, stable)
    /// and drops the rest; a rollout cut short keeps its first rows.
    pub fn truncate(&mut self, rows: usize) {
        if rows >= self.len() {
            return;
        }
        let mut keep = vec![false; self.len()];
        match rollout_order(&self.rollout) {
            Some(order) => order.iter().take(rows).for_each(|&i| keep[i] = true),
            None => keep[..rows].iter_mut().for_each(|k| *k = true),
        }
        fn filter<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| k.next().copied().unwrap_or(false));
        }
        filter(&mut self.rollout, &keep);
        filter(&mut self.segment, &keep);
        filter(&mut self.gait, &keep);
        filter(&mut self.perturbed, &keep);
        for c in &mut self.floats {
            filter(c, &keep);
        }
        for c in &mut self.contact {
            filter(c, &keep);
        }
        self.rollouts = self.rollout.iter().copied().collect();
        self.last_rollout = None;
    }

    /// Merges many writers (any order gives the same finished file).
    pub fn merge_all(
        schema: Arc<DatasetSchema>,
        parts: impl IntoIterator<Item = DatasetWriter>,
    ) -> Result<DatasetWriter, DatasetError> {
        let parts: Vec<DatasetWriter> = parts.into_iter().collect();
        let rows = parts.iter().map(|p| p.len()).sum();
        let mut out = DatasetWriter::with_capacity(schema, rows);
        for p in parts {
            out.merge(p)?;
        }
        Ok(out)
    }

    /// The rows as a DataFrame in schema column order, sorted by rollout (stable).
    pub fn into_frame(self) -> Result<DataFrame, DatasetError> {
        let order = rollout_order(&self.rollout);
        let gather_u32 = |v: Vec<u32>| -> Vec<u32> {
            match &order {
                Some(o) => o.iter().map(|&i| v[i]).collect(),
                None => v,
            }
        };
        let gather_f64 = |v: Vec<f64>| -> Vec<f64> {
            match &order {
                Some(o) => o.iter().map(|&i| v[i]).collect(),
                None => v,
            }
        };
        let gather_bool = |v: Vec<bool>| -> Vec<bool> {
            match &order {
                Some(o) => o.iter().map(|&i| v[i]).collect(),
                None => v,
            }
        };
        let n = self.rollout.len();
        let schema = self.schema;
        let mut floats = self.floats.into_iter();
        let mut contact = self.contact.into_iter();
        let mut rollout = Some(self.rollout);
        let mut segment = Some(self.segment);
        let mut gait = Some(self.gait);
        let mut perturbed = Some(self.perturbed);
        let mut columns: Vec<Column> = Vec::with_capacity(schema.columns().len());
        for spec in schema.columns() {
            let name = PlSmallStr::from(spec.name.as_str());
            let col = match (spec.name.as_str(), spec.dtype) {
                ("rollout", _) => {
                    UInt32Chunked::from_vec(name, gather_u32(rollout.take().unwrap_or_default()))
                        .into_column()
                }
                ("segment", _) => {
                    UInt32Chunked::from_vec(name, gather_u32(segment.take().unwrap_or_default()))
                        .into_column()
                }
                ("gait", _) => {
                    let ids = gather_u32(gait.take().unwrap_or_default());
                    let names = schema.gaits();
                    StringChunked::from_iter_values(
                        name,
                        ids.iter().map(|&g| names[g as usize].as_str()),
                    )
                    .into_column()
                }
                ("perturbed", _) => BooleanChunked::from_slice(
                    name,
                    &gather_bool(perturbed.take().unwrap_or_default()),
                )
                .into_column(),
                (_, ColumnDtype::F64) => {
                    Float64Chunked::from_vec(name, gather_f64(floats.next().unwrap_or_default()))
                        .into_column()
                }
                (_, ColumnDtype::Bool) => BooleanChunked::from_slice(
                    name,
                    &gather_bool(contact.next().unwrap_or_default()),
                )
                .into_column(),
                (other, dtype) => {
                    return Err(DatasetError::SchemaMismatch {
                        path: PathBuf::new(),
                        detail: format!("writer has no buffer for `{other}` ({dtype:?})"),
                    })
                }
            };
            columns.push(col);
        }
        // Columns are built from one schema (unique names) and equal-length buffers.
        DataFrame::new(n, columns).map_err(|e| DatasetError::polars(PathBuf::new(), e))
    }

    /// Writes `dir/samples.parquet` and `dir/dataset.json` (creating `dir`); each file is written
    /// to a temporary name and renamed, so a reader never sees half a dataset.
    pub fn finish(self, dir: &Path) -> Result<WrittenDataset, DatasetError> {
        self.finish_with(dir, &[])
    }

    /// [`finish`](Self::finish) with extra columns after the schema's, each one value for
    /// every row (a DAgger round's number and expert share); the sidecar's attributes list
    /// them under `extra_columns`. Readers of the schema's columns ignore them.
    pub fn finish_with(
        mut self,
        dir: &Path,
        extra: &[(&str, ConstantColumn)],
    ) -> Result<WrittenDataset, DatasetError> {
        std::fs::create_dir_all(dir).map_err(|e| DatasetError::io(dir, e))?;
        let rows = self.len();
        let rollouts = self.rollouts.len();
        if !extra.is_empty() {
            let listed: serde_json::Map<String, serde_json::Value> = extra
                .iter()
                .map(|(name, c)| (name.to_string(), c.to_json()))
                .collect();
            self.attributes
                .insert("extra_columns".into(), serde_json::Value::Object(listed));
        }
        let sidecar = DatasetSidecar::new(
            &self.schema,
            rows as u64,
            rollouts as u64,
            self.attributes.clone(),
        );
        let json = sidecar.to_json();
        let mut frame = self.into_frame()?;
        for (name, c) in extra {
            let col = c.column(name, rows);
            frame
                .with_column(col)
                .map_err(|e| DatasetError::polars(dir, e))?;
        }

        let parquet = dir.join(PARQUET_FILE);
        let tmp = dir.join(format!("{PARQUET_FILE}.tmp"));
        let file = File::create(&tmp).map_err(|e| DatasetError::io(&tmp, e))?;
        let mut out = BufWriter::new(file);
        let parquet_bytes = ParquetWriter::new(&mut out)
            .with_compression(ParquetCompression::Zstd(None))
            .with_key_value_metadata(Some(KeyValueMetadata::from_static(vec![(
                PARQUET_METADATA_KEY.to_string(),
                json.clone(),
            )])))
            .finish(&mut frame)
            .map_err(|e| DatasetError::polars(&tmp, e))?;
        out.flush().map_err(|e| DatasetError::io(&tmp, e))?;
        drop(out);
        std::fs::rename(&tmp, &parquet).map_err(|e| DatasetError::io(&parquet, e))?;

        let side = dir.join(SIDECAR_FILE);
        let tmp = dir.join(format!("{SIDECAR_FILE}.tmp"));
        std::fs::write(&tmp, json.as_bytes()).map_err(|e| DatasetError::io(&tmp, e))?;
        std::fs::rename(&tmp, &side).map_err(|e| DatasetError::io(&side, e))?;
        Ok(WrittenDataset {
            dir: dir.to_path_buf(),
            parquet,
            rows,
            rollouts,
            parquet_bytes,
        })
    }
}

/// The stable permutation sorting rows by rollout id, or `None` when already sorted.
fn rollout_order(rollout: &[u32]) -> Option<Vec<usize>> {
    if rollout.windows(2).all(|w| w[0] <= w[1]) {
        return None;
    }
    let mut order: Vec<usize> = (0..rollout.len()).collect();
    order.sort_by_key(|&i| rollout[i]);
    Some(order)
}

/// One value for every row of an extra dataset column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConstantColumn {
    /// An unsigned integer column.
    U32(u32),
    /// A float column.
    F64(f64),
}

impl ConstantColumn {
    fn column(&self, name: &str, rows: usize) -> Column {
        let name = PlSmallStr::from(name);
        match *self {
            ConstantColumn::U32(v) => UInt32Chunked::from_vec(name, vec![v; rows]).into_column(),
            ConstantColumn::F64(v) => Float64Chunked::from_vec(name, vec![v; rows]).into_column(),
        }
    }

    fn to_json(self) -> serde_json::Value {
        match self {
            ConstantColumn::U32(v) => serde_json::json!(v),
            ConstantColumn::F64(v) => serde_json::json!(v),
        }
    }
}
