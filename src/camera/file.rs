//! Camera model files (`camera-models/*.toml`): parsing, validation, the compiled-in NanoCam
//! files, and intrinsics in pixels as OpenCV's camera matrix gives them.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{CameraModel, Distortion};
use crate::validate::{check_finite, check_positive, InvalidValue};

/// Why a camera model file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CameraFileError {
    /// The file could not be read.
    #[error("cannot read camera model {path}: {error}")]
    Io {
        /// The path given.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The file is not valid TOML, has an unknown key or a value of the wrong type.
    #[error("invalid camera model {source_name}: {message}")]
    Parse {
        /// The file (or the name of the compiled-in text).
        source_name: String,
        /// What the parser said.
        message: String,
    },
    /// A value is out of its allowed range (the key names the file and the field).
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
}

impl CameraFileError {
    /// A camera file is the user's: every case is theirs to fix.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::UserInput
    }
}

/// The default camera file, compiled in so the default scenario works from any directory.
pub const NANOCAM_C1U_TOML: &str = include_str!("../../camera-models/nanocam-c1u.toml");
/// The 70 mm lens option.
pub const NANOCAM_C1U_70MM_TOML: &str = include_str!("../../camera-models/nanocam-c1u-70mm.toml");

/// A camera model file (`camera-models/*.toml`), as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Human-readable name.
    pub name: String,
    /// Lens focal length (mm).
    pub focal_length_mm: f64,
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
    /// Square pixel pitch (um).
    pub pixel_pitch_um: f64,
    /// Sensor output bit depth (bits), 1 to 16.
    pub bit_depth: u32,
    /// Principal point (px); the image centre when left out.
    #[serde(default)]
    pub principal_point_px: Option<[f64; 2]>,
    /// Lens distortion; zero when left out.
    #[serde(default)]
    pub distortion: Distortion,
    /// The RMS reprojection error of the calibration that wrote this file (px), when one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration_rms_px: Option<f64>,
    /// The lens's f-number, when known (the scenario's `[camera] focus_distance_m` uses it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_number: Option<f64>,
}

/// A camera's intrinsics in pixels, as OpenCV's camera matrix gives them, with what a camera file
/// adds (name, pitch, bit depth).
#[derive(Debug, Clone, PartialEq)]
pub struct Intrinsics {
    /// Human-readable name.
    pub name: String,
    /// Focal length in x (px).
    pub fx: f64,
    /// Focal length in y (px).
    pub fy: f64,
    /// Principal point x (px).
    pub cx: f64,
    /// Principal point y (px).
    pub cy: f64,
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
    /// Pixel pitch (um).
    pub pixel_pitch_um: f64,
    /// Sensor bit depth (bits).
    pub bit_depth: u32,
    /// Lens distortion.
    pub distortion: Distortion,
}

impl CameraModel {
    /// Parse and validate a camera file's text. `source` names it in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self, CameraFileError> {
        let file: CameraFile = toml::from_str(text).map_err(|e| CameraFileError::Parse {
            source_name: source.to_string(),
            message: e.to_string(),
        })?;
        Self::from_file(&file, source)
    }

    /// Read a camera file from disk. The two shipped models (`camera-models/nanocam-c1u.toml`,
    /// `camera-models/nanocam-c1u-70mm.toml`) are compiled in and used when a path ending in that
    /// name is not on disk, so the default scenario works from any directory.
    pub fn load(path: &Path) -> Result<Self, CameraFileError> {
        match std::fs::read_to_string(path) {
            Ok(text) => Self::from_toml_str(&text, &path.display().to_string()),
            Err(error) => {
                let name = path.to_string_lossy();
                let builtin = if name.ends_with("camera-models/nanocam-c1u.toml") {
                    Some(NANOCAM_C1U_TOML)
                } else if name.ends_with("camera-models/nanocam-c1u-70mm.toml") {
                    Some(NANOCAM_C1U_70MM_TOML)
                } else {
                    None
                };
                match builtin {
                    Some(text) => Self::from_toml_str(text, &name),
                    None => Err(CameraFileError::Io {
                        path: path.to_path_buf(),
                        error,
                    }),
                }
            }
        }
    }

    /// Validate a parsed camera file.
    pub fn from_file(file: &CameraFile, source: &str) -> Result<Self, CameraFileError> {
        let key = |k: &str| format!("{source}: {k}");
        check_positive(&key("focal_length_mm"), file.focal_length_mm)?;
        check_positive(&key("pixel_pitch_um"), file.pixel_pitch_um)?;
        let (w, h) = (file.width_px as f64, file.height_px as f64);
        let [cx, cy] = file
            .principal_point_px
            .unwrap_or([(w - 1.0) / 2.0, (h - 1.0) / 2.0]);
        let f_px = file.focal_length_mm / (file.pixel_pitch_um * 1e-3);
        if let Some(n) = file.f_number {
            crate::validate::check_range(&key("f_number"), n, 0.5, 64.0, "")?;
        }
        let mut model = Self::from_intrinsics(
            Intrinsics {
                name: file.name.clone(),
                fx: f_px,
                fy: f_px,
                cx,
                cy,
                width_px: file.width_px,
                height_px: file.height_px,
                pixel_pitch_um: file.pixel_pitch_um,
                bit_depth: file.bit_depth,
                distortion: file.distortion,
            },
            source,
        )?;
        model.f_number = file.f_number;
        Ok(model)
    }

    /// Validate intrinsics in pixels (an OpenCV camera matrix's fx, fy, cx, cy); `source` names
    /// them in errors. The focal length in mm is fx times the pitch.
    pub fn from_intrinsics(i: Intrinsics, source: &str) -> Result<Self, CameraFileError> {
        let key = |k: &str| format!("{source}: {k}");
        check_positive(&key("fx"), i.fx)?;
        check_positive(&key("fy"), i.fy)?;
        check_positive(&key("pixel_pitch_um"), i.pixel_pitch_um)?;
        for (k, v) in [("width_px", i.width_px), ("height_px", i.height_px)] {
            if !(2..=65536).contains(&v) {
                return Err(InvalidValue::new(key(k), v, "an integer from 2 to 65536").into());
            }
        }
        if !(1..=16).contains(&i.bit_depth) {
            return Err(InvalidValue::new(key("bit_depth"), i.bit_depth, "1 to 16 bits").into());
        }
        let (w, h) = (i.width_px as f64, i.height_px as f64);
        check_finite(&key("principal_point_px[0]"), i.cx)?;
        check_finite(&key("principal_point_px[1]"), i.cy)?;
        if !(-0.5..=w - 0.5).contains(&i.cx) || !(-0.5..=h - 0.5).contains(&i.cy) {
            return Err(InvalidValue::new(
                key("principal_point_px"),
                format!("[{}, {}]", i.cx, i.cy),
                "a point inside the image",
            )
            .into());
        }
        let d = i.distortion;
        for (k, v) in [
            ("k1", d.k1),
            ("k2", d.k2),
            ("p1", d.p1),
            ("p2", d.p2),
            ("k3", d.k3),
        ] {
            check_finite(&key(&format!("distortion.{k}")), v)?;
        }
        Ok(Self {
            name: i.name,
            focal_length_mm: i.fx * i.pixel_pitch_um * 1e-3,
            pixel_pitch_um: i.pixel_pitch_um,
            fx: i.fx,
            fy: i.fy,
            cx: i.cx,
            cy: i.cy,
            width_px: i.width_px,
            height_px: i.height_px,
            bit_depth: i.bit_depth,
            distortion: d,
            f_number: None,
        })
    }

    /// The camera as a camera file (a camera file has one focal length: `None` when fx and fy
    /// differ by more than 1e-9 of fx).
    pub fn to_file(&self, calibration_rms_px: Option<f64>) -> Option<CameraFile> {
        ((self.fx - self.fy).abs() <= 1e-9 * self.fx).then(|| CameraFile {
            name: self.name.clone(),
            focal_length_mm: self.focal_length_mm,
            width_px: self.width_px,
            height_px: self.height_px,
            pixel_pitch_um: self.pixel_pitch_um,
            bit_depth: self.bit_depth,
            principal_point_px: Some([self.cx, self.cy]),
            distortion: self.distortion,
            calibration_rms_px,
            f_number: self.f_number,
        })
    }

    /// The thesis's camera (Table 4.1): NanoCam C1U, 35 mm, 2048 x 1536, 3.1 um.
    pub fn nanocam_c1u() -> Self {
        match Self::from_toml_str(NANOCAM_C1U_TOML, "camera-models/nanocam-c1u.toml") {
            Ok(c) => c,
            Err(e) => panic!("the compiled-in camera file is invalid: {e}"),
        }
    }
}
