//! Reading `.rrd` recordings back with rerun's own decoder (tests, and users without a viewer).

use std::collections::BTreeMap;
use std::path::Path;

use super::VizError;

/// What an `.rrd` recording holds, as decoded by rerun.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RrdSummary {
    /// Number of log messages of any kind.
    pub messages: usize,
    /// Data chunks per entity path.
    pub chunks_per_entity: BTreeMap<String, usize>,
    /// Application ids found in the store infos.
    pub app_ids: Vec<String>,
    /// Blueprint stores announced in the file.
    pub blueprint_stores: usize,
    /// Data chunks in blueprint stores.
    pub blueprint_chunks: usize,
    /// Blueprint activation commands (a complete layout sent for the viewer to use).
    pub blueprint_activations: usize,
    /// Views in the blueprint (`/view/<id>` entities).
    pub blueprint_views: usize,
    /// Every store seen, as "Kind:id".
    pub stores: Vec<String>,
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
        let store = format!("{:?}:{:?}", msg.store_id().kind(), msg.store_id());
        if !summary.stores.contains(&store) {
            summary.stores.push(store);
        }
        match &msg {
            LogMsg::SetStoreInfo(info) => {
                if info.info.store_id.kind() == rerun::StoreKind::Blueprint {
                    summary.blueprint_stores += 1;
                    continue;
                }
                let app = info.info.application_id().to_string();
                if !summary.app_ids.contains(&app) {
                    summary.app_ids.push(app);
                }
            }
            LogMsg::ArrowMsg(store, arrow) => {
                let chunk = rerun::log::Chunk::from_arrow_msg(arrow)
                    .map_err(|e| read_err(e.to_string()))?;
                let path = chunk.entity_path().to_string();
                if store.kind() == rerun::StoreKind::Blueprint {
                    summary.blueprint_chunks += 1;
                    let parts: Vec<&str> = path.trim_start_matches('/').split('/').collect();
                    if let ["view", _] = parts.as_slice() {
                        summary.blueprint_views += 1;
                    }
                    continue;
                }
                *summary.chunks_per_entity.entry(path).or_default() += 1;
            }
            LogMsg::BlueprintActivationCommand(_) => summary.blueprint_activations += 1,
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
    use super::super::{Recorder, APP_ID};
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
