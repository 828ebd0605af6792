//! The rerun adapter: the only module that touches the `rerun` crate.
//!
//! A [`Recorder`] wraps a `rerun::RecordingStream` writing to an `.rrd` file or to memory, and logs
//! heliotwist's own types. [`read_rrd`] decodes a recording with rerun's own decoder, so tests and
//! users can check what a file holds without a viewer.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::blade::Mode;

/// Application id of every heliotwist recording.
pub const APP_ID: &str = "heliotwist";

/// Why a recording could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The recording stream could not be created (file not writable, viewer not found, ...).
    #[error("cannot open rerun recording {target}: {message}")]
    Open {
        /// File path or sink name.
        target: String,
        /// rerun's message.
        message: String,
    },
    /// Logging or flushing failed.
    #[error("rerun logging failed: {0}")]
    Log(String),
    /// An `.rrd` file could not be read or decoded.
    #[error("cannot read rerun recording {path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// A rerun recording in progress.
pub struct Recorder {
    rec: rerun::RecordingStream,
}

/// The in-memory messages of a recording made with [`Recorder::in_memory`].
pub struct MemoryRecording {
    storage: rerun::sink::MemorySinkStorage,
}

impl MemoryRecording {
    /// Flush and encode everything logged so far as the bytes of an `.rrd` file.
    pub fn rrd_bytes(&self) -> Result<Vec<u8>, VizError> {
        self.storage
            .drain_as_bytes()
            .map_err(|e| VizError::Log(e.to_string()))
    }
}

impl Recorder {
    /// Record to an `.rrd` file (created or truncated).
    pub fn to_file(path: &Path) -> Result<Self, VizError> {
        let rec = rerun::RecordingStreamBuilder::new(APP_ID)
            .save(path)
            .map_err(|e| VizError::Open {
                target: path.display().to_string(),
                message: e.to_string(),
            })?;
        Ok(Self { rec })
    }

    /// Record to memory; the second value reads the messages back.
    pub fn in_memory() -> Result<(Self, MemoryRecording), VizError> {
        let (rec, storage) = rerun::RecordingStreamBuilder::new(APP_ID)
            .memory()
            .map_err(|e| VizError::Open {
                target: "memory".to_string(),
                message: e.to_string(),
            })?;
        Ok((Self { rec }, MemoryRecording { storage }))
    }

    /// Log mode shapes as 2D line strips under `modes/{family}/mode_{k}`: span position (m) on x,
    /// normalised twist on y (scaled by `y_scale_m` so the shapes read at the span's scale).
    pub fn log_mode_shapes(
        &self,
        family: &str,
        rung_span_m: &[f64],
        modes: &[Mode],
        y_scale_m: f64,
    ) -> Result<(), VizError> {
        let offset = rung_span_m.len() - modes.first().map_or(0, |m| m.shape.len());
        for mode in modes {
            let strip: Vec<[f32; 2]> = rung_span_m[offset..]
                .iter()
                .zip(&mode.shape)
                .map(|(x, s)| [*x as f32, (-s * y_scale_m) as f32])
                .collect();
            self.rec
                .log(
                    format!("modes/{family}/mode_{}", mode.mode),
                    &rerun::LineStrips2D::new([strip]).with_labels([format!(
                        "mode {}: {:.4}/rev, zeta {:.3e}",
                        mode.mode, mode.freq_per_rev, mode.damping_ratio
                    )]),
                )
                .map_err(|e| VizError::Log(e.to_string()))?;
        }
        Ok(())
    }

    /// Flush everything to the sink and close the recording.
    pub fn finish(self) -> Result<(), VizError> {
        self.rec
            .flush_blocking()
            .map_err(|e| VizError::Log(e.to_string()))
    }
}

/// What an `.rrd` recording holds, as decoded by rerun.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RrdSummary {
    /// Number of log messages of any kind.
    pub messages: usize,
    /// Data chunks per entity path.
    pub chunks_per_entity: BTreeMap<String, usize>,
    /// Application ids found in the store infos.
    pub app_ids: Vec<String>,
}

/// Decode `.rrd` bytes with rerun's decoder and summarise them.
pub fn summarize_rrd_bytes(bytes: &[u8], path: &Path) -> Result<RrdSummary, VizError> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::LogMsg;
    let read_err = |message: String| VizError::Read {
        path: path.to_path_buf(),
        message,
    };
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(bytes))
        .map_err(|e| read_err(e.to_string()))?;
    let mut summary = RrdSummary::default();
    for msg in decoder {
        let msg = msg.map_err(|e| read_err(e.to_string()))?;
        summary.messages += 1;
        match &msg {
            LogMsg::SetStoreInfo(info) => {
                let app = info.info.application_id().to_string();
                if !summary.app_ids.contains(&app) {
                    summary.app_ids.push(app);
                }
            }
            LogMsg::ArrowMsg(_, arrow) => {
                let chunk = rerun::log::Chunk::from_arrow_msg(arrow)
                    .map_err(|e| read_err(e.to_string()))?;
                *summary
                    .chunks_per_entity
                    .entry(chunk.entity_path().to_string())
                    .or_default() += 1;
            }
            LogMsg::BlueprintActivationCommand(_) => {}
        }
    }
    Ok(summary)
}

/// Read and summarise an `.rrd` file.
pub fn read_rrd(path: &Path) -> Result<RrdSummary, VizError> {
    let bytes = std::fs::read(path).map_err(|e| VizError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    summarize_rrd_bytes(&bytes, path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blade::{BladeParams, LadderModel};

    /// Log the first three clamped modes to memory and decode them back with rerun's decoder: one
    /// entity per mode, under the heliotwist application id.
    #[test]
    fn memory_recording_reads_back() {
        let model = LadderModel::new(&BladeParams::thesis());
        let modes = model.clamped_root_modes(3).expect("modes");
        let (rec, mem) = Recorder::in_memory().expect("memory sink");
        rec.log_mode_shapes("clamped", &model.rung_span_m, &modes, 10.0)
            .expect("log");
        rec.finish().expect("flush");
        let bytes = mem.rrd_bytes().expect("encode");
        let summary = summarize_rrd_bytes(&bytes, Path::new("memory")).expect("decode");
        assert_eq!(summary.app_ids, vec![APP_ID.to_string()]);
        for k in 1..=3 {
            let key = format!("/modes/clamped/mode_{k}");
            assert!(
                summary.chunks_per_entity.contains_key(&key),
                "{key} missing from {:?}",
                summary.chunks_per_entity
            );
        }
        assert_eq!(
            summary
                .chunks_per_entity
                .keys()
                .filter(|k| k.starts_with("/modes/"))
                .count(),
            3,
            "{:?}",
            summary.chunks_per_entity
        );
    }
}
