//! The ground truth written beside every frame (`FRAME.json`), documented in
//! `synthetic-data/README.md`. Naming follows BOP where it fits (`cam_K`, `cam_R_m2c`/`cam_t_m2c`
//! become `cam_K`, `cam_R_b2c`, `cam_t_b2c_m`: blade frame to camera frame, metres rather than BOP's
//! millimetres).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Frame, Scene};
use crate::camera::{EdgePixels, MountedCamera};
use crate::geometry::DeformedBlade;

/// Format tag of the truth files.
pub const TRUTH_FORMAT: &str = "heliotwist-frame-truth/1";

/// The sensing station in a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationTruth {
    /// Span position (m).
    pub span_m: f64,
    /// True differential twist theta_station - theta_1 (rad).
    pub true_differential_twist_rad: f64,
    /// The same in degrees.
    pub true_differential_twist_deg: f64,
    /// True leading- and trailing-edge pixels (u, v) at the station (`leading_edge_px`,
    /// `trailing_edge_px`); null when outside the frame.
    #[serde(flatten)]
    pub edges: EdgePixels,
}

/// Ground truth of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTruth {
    /// Always [`TRUTH_FORMAT`].
    pub format: String,
    /// Image file name (relative to this file).
    pub image: String,
    /// Width (px).
    pub width_px: u32,
    /// Height (px).
    pub height_px: u32,
    /// Bit depth of the values in the 16-bit PNG.
    pub bit_depth: u32,
    /// Intrinsic matrix K, row-major (px).
    #[serde(rename = "cam_K")]
    pub cam_k: [f64; 9],
    /// OpenCV distortion (k1, k2, p1, p2, k3).
    pub distortion: [f64; 5],
    /// Rotation blade frame -> camera frame, row-major.
    #[serde(rename = "cam_R_b2c")]
    pub cam_r_b2c: [f64; 9],
    /// Translation blade -> camera (m): point_in_camera = R point_in_blade + t.
    pub cam_t_b2c_m: [f64; 3],
    /// Camera centre in the blade frame (m).
    pub camera_in_blade_m: [f64; 3],
    /// Camera tilt toward the blade (deg).
    pub camera_tilt_deg: f64,
    /// Camera roll about its optical axis (deg); absent in files written before it existed.
    #[serde(default)]
    pub camera_roll_deg: f64,
    /// Camera yaw on its mount (deg); 0 in truth files written before it existed.
    #[serde(default)]
    pub camera_yaw_deg: f64,
    /// Blade span (m).
    pub span_m: f64,
    /// Chord (m).
    pub chord_m: f64,
    /// Span position of every geometry rung (m).
    pub rung_span_m: Vec<f64>,
    /// Differential twist of every geometry rung (rad).
    pub rung_twist_rad: Vec<f64>,
    /// Solar pressure of the coning (Pa).
    pub solar_pressure_pa: f64,
    /// Coning tip deflection (m).
    pub coning_tip_deflection_m: f64,
    /// The sensing station.
    pub station: StationTruth,
    /// The scene and sensor settings used.
    pub scene: Scene,
    /// Noise seed.
    pub seed: u64,
    /// How the twist was given: `"profile:<name>:<amplitude_deg>"` or `"state"`.
    pub twist_source: String,
}

impl FrameTruth {
    /// Build the truth of a frame.
    pub fn new(
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
        seed: u64,
        image: &str,
        twist_source: &str,
    ) -> Self {
        let k = camera.model.k_matrix();
        let r = camera.mount.camera_from_blade_rotation();
        let iso = camera.mount.camera_from_blade();
        let t = iso.translation.vector;
        let c = camera.mount.camera_in_blade();
        let d = camera.model.distortion;
        let twist = blade.twist_at(station_m);
        let m9 = |m: &nalgebra::Matrix3<f64>| {
            [
                m[(0, 0)],
                m[(0, 1)],
                m[(0, 2)],
                m[(1, 0)],
                m[(1, 1)],
                m[(1, 2)],
                m[(2, 0)],
                m[(2, 1)],
                m[(2, 2)],
            ]
        };
        Self {
            format: TRUTH_FORMAT.to_string(),
            image: image.to_string(),
            width_px: camera.model.width_px,
            height_px: camera.model.height_px,
            bit_depth: camera.model.bit_depth,
            cam_k: m9(&k),
            distortion: d.to_opencv(),
            cam_r_b2c: m9(r.matrix()),
            cam_t_b2c_m: [t.x, t.y, t.z],
            camera_in_blade_m: [c.x, c.y, c.z],
            camera_tilt_deg: camera.mount.tilt_rad.to_degrees(),
            camera_roll_deg: camera.mount.roll_rad.to_degrees(),
            camera_yaw_deg: camera.mount.yaw_rad.to_degrees(),
            span_m: blade.coning.span_m,
            chord_m: blade.chord_m,
            rung_span_m: blade.rung_span_m.clone(),
            rung_twist_rad: blade.twist_rad.clone(),
            solar_pressure_pa: blade.coning.solar_pressure_pa,
            coning_tip_deflection_m: blade.coning.tip_deflection_m(),
            station: StationTruth {
                span_m: station_m,
                true_differential_twist_rad: twist,
                true_differential_twist_deg: twist.to_degrees(),
                edges: camera.edge_pixels(&blade.edges_at(station_m)),
            },
            scene: *scene,
            seed,
            twist_source: twist_source.to_string(),
        }
    }
}

/// A frame or truth file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("writing {path}: {message}")]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// Write a frame (16-bit PNG) and its truth (JSON) atomically: temporary files renamed into place.
pub fn write_frame(
    frame: &Frame,
    truth: &FrameTruth,
    png: &Path,
    json: &Path,
) -> Result<(), WriteError> {
    write_encoded_frame(frame, truth, png, json, &Encoded::Png)
}

/// Write a frame without a truth file (a dark or flat calibration frame) in an encoding.
pub fn write_encoded_image(
    frame: &Frame,
    path: &Path,
    encoding: &Encoded,
) -> Result<(), WriteError> {
    let tmp = encode_to_partial(frame, path, encoding)?;
    std::fs::rename(&tmp, path).map_err(|e| WriteError {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Encode `frame` into `path`'s partial file (renamed into place by the caller once everything
/// of the write is done); returns the partial file's path.
fn encode_to_partial(
    frame: &Frame,
    path: &Path,
    encoding: &Encoded,
) -> Result<std::path::PathBuf, WriteError> {
    use super::encoding::{encode_jpeg, pack_raw10, to_raw16};
    let err = |message: String| WriteError {
        path: path.to_path_buf(),
        message,
    };
    let tmp = path.with_extension("frame.partial");
    match *encoding {
        Encoded::Png => frame
            .save_with_format(&tmp, image::ImageFormat::Png)
            .map_err(|e| err(e.to_string()))?,
        Encoded::Raw10Packed => {
            let bytes = pack_raw10(frame).map_err(|e| err(e.to_string()))?;
            std::fs::write(&tmp, bytes).map_err(|e| err(e.to_string()))?;
        }
        Encoded::Raw10Unpacked => {
            std::fs::write(&tmp, to_raw16(frame)).map_err(|e| err(e.to_string()))?
        }
        Encoded::Jpeg { max_dn, quality } => {
            let bytes = encode_jpeg(frame, max_dn, quality).map_err(err)?;
            std::fs::write(&tmp, bytes).map_err(|e| err(e.to_string()))?;
        }
    }
    Ok(tmp)
}

/// How [`write_encoded_frame`] writes the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoded {
    /// 16-bit grey PNG.
    Png,
    /// MIPI RAW10, packed.
    Raw10Packed,
    /// RAW10 in a 16-bit little-endian container.
    Raw10Unpacked,
    /// The camera's 8-bit JPEG of a `max_dn` sensor at a quality (1 to 100).
    Jpeg {
        /// The sensor's largest value.
        max_dn: u16,
        /// JPEG quality.
        quality: u8,
    },
}

/// [`write_frame`] in another of the camera's encodings (`render::encoding`).
pub fn write_encoded_frame(
    frame: &Frame,
    truth: &FrameTruth,
    path: &Path,
    json: &Path,
    encoding: &Encoded,
) -> Result<(), WriteError> {
    let err = |path: &Path, message: String| WriteError {
        path: path.to_path_buf(),
        message,
    };
    let tmp_png = encode_to_partial(frame, path, encoding)?;
    let png = path;
    let text = serde_json::to_string_pretty(truth).map_err(|e| err(json, e.to_string()))?;
    let tmp_json = json.with_extension("json.partial");
    std::fs::write(&tmp_json, text).map_err(|e| err(json, e.to_string()))?;
    std::fs::rename(&tmp_png, png).map_err(|e| err(png, e.to_string()))?;
    std::fs::rename(&tmp_json, json).map_err(|e| err(json, e.to_string()))?;
    Ok(())
}
