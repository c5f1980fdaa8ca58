//! stub
use std::path::{Path, PathBuf};
use super::PlotSweepError;
/// stub
pub fn plot_map_dir(_dir: &Path) -> Result<Vec<PathBuf>, PlotSweepError> { Ok(Vec::new()) }
