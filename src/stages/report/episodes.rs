//! The concatenated `episodes_all` table of a report: every eval output's episodes, in display
//! order (the episode table itself is `stages::table::episodes`).

use std::path::{Path, PathBuf};

use super::error::ReportError;
use crate::stages::table::{episodes_table, load_episodes, Episode};

/// All episodes of several eval outputs, in display order.
pub fn load_all_episodes(dirs: &[PathBuf]) -> Result<Vec<Episode>, ReportError> {
    let mut all = Vec::new();
    for d in dirs {
        all.extend(load_episodes(d)?);
    }
    if all.is_empty() {
        return Err(ReportError::NoEpisodes {
            dirs: dirs.to_vec(),
        });
    }
    all.sort_by(Episode::order);
    Ok(all)
}

/// Writes `stem.parquet` and `stem.csv` with every episode.
pub fn write_episodes(episodes: &[Episode], stem: &Path) -> Result<(), ReportError> {
    Ok(episodes_table(episodes).write(stem)?)
}
