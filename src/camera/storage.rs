//! Camera files: heliotwist's TOML ([`super::file`]) or OpenCV's FileStorage YAML/XML/JSON
//! (`camera_matrix`, `distortion_coefficients`, `image_width`, `image_height`: the file users of
//! OpenCV already have), chosen by the file's extension, read and written here.

use std::path::Path;

use super::{CameraFileError, CameraModel, Distortion, Intrinsics};
use crate::cv::calib::{self, StorageError, StoredCamera};
use crate::cv::CvError;
use crate::validate::{ErrorKind, InvalidValue};

/// Whether a path names an OpenCV FileStorage file (`.yaml`, `.yml`, `.xml`, `.json`).
pub fn is_file_storage(path: &Path) -> bool {
    matches!(
        path.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref(),
        Some("yaml" | "yml" | "xml" | "json")
    )
}

/// The NanoCam's pitch (um) and bit depth, taken for a FileStorage file that does not say (OpenCV's
/// files carry the intrinsics in pixels only).
pub const DEFAULT_PITCH_UM: f64 = 3.1;
/// The NanoCam's bit depth, likewise.
pub const DEFAULT_BIT_DEPTH: u32 = 10;

/// Load a camera file: OpenCV FileStorage by extension, heliotwist's TOML otherwise. A file
/// OpenCV cannot parse is the user's: [`CameraFileError::Parse`] with OpenCV's message.
pub fn load_camera(path: &Path) -> Result<CameraModel, CameraFileError> {
    if !is_file_storage(path) {
        return CameraModel::load(path);
    }
    if !path.exists() {
        return Err(CameraFileError::Io {
            path: path.to_path_buf(),
            error: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    let source = path.display().to_string();
    let stored = calib::read_camera_storage(path).map_err(|e| match e {
        StorageError::Cv(e) => CameraFileError::Parse {
            source_name: source.clone(),
            message: e.message,
        },
        StorageError::MissingKey(key) => CameraFileError::Invalid(InvalidValue::new(
            format!("{source}: {key}"),
            "missing or malformed",
            "OpenCV's camera file keys: image_width, image_height, camera_matrix (3 x 3), distortion_coefficients",
        )),
    })?;
    camera_from_storage(stored, &source)
}

fn camera_from_storage(s: StoredCamera, source: &str) -> Result<CameraModel, CameraFileError> {
    let invalid = |key: &str, value: String, allowed: &str| -> CameraFileError {
        CameraFileError::Invalid(InvalidValue::new(
            format!("{source}: {key}"),
            value,
            allowed,
        ))
    };
    let k = s.k;
    if k[(0, 1)] != 0.0
        || k[(1, 0)] != 0.0
        || k[(2, 0)] != 0.0
        || k[(2, 1)] != 0.0
        || k[(2, 2)] != 1.0
    {
        return Err(invalid(
            "camera_matrix",
            format!("{:?}", k.as_slice()),
            "[[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)",
        ));
    }
    let d = &s.distortion;
    if d.len() > 5 || d.iter().skip(5).any(|v| *v != 0.0) {
        return Err(invalid(
            "distortion_coefficients",
            format!("{} coefficients", d.len()),
            "up to 5 (k1, k2, p1, p2, k3): the rational and thin-prism models are not supported",
        ));
    }
    let dim = |key: &str, v: i32| -> Result<u32, CameraFileError> {
        u32::try_from(v).map_err(|_| invalid(key, v.to_string(), "a positive integer"))
    };
    let bit_depth = match s.bit_depth {
        Some(b) => dim("bit_depth", b)?,
        None => DEFAULT_BIT_DEPTH,
    };
    CameraModel::from_intrinsics(
        Intrinsics {
            name: s
                .name
                .unwrap_or_else(|| format!("OpenCV camera file {source}")),
            fx: k[(0, 0)],
            fy: k[(1, 1)],
            cx: k[(0, 2)],
            cy: k[(1, 2)],
            width_px: dim("image_width", s.width_px)?,
            height_px: dim("image_height", s.height_px)?,
            pixel_pitch_um: s.pixel_pitch_um.unwrap_or(DEFAULT_PITCH_UM),
            bit_depth,
            distortion: Distortion::from_opencv(d),
        },
        source,
    )
}

/// Save a camera: OpenCV FileStorage by extension (`.yaml`, `.yml`, `.xml`, `.json`), heliotwist's
/// TOML otherwise (`header` becomes its comment lines). `rms_px` is the calibration's reprojection
/// error, kept in either file.
pub fn save_camera(
    path: &Path,
    camera: &CameraModel,
    rms_px: Option<f64>,
    header: &str,
) -> Result<(), SaveError> {
    if is_file_storage(path) {
        let k = camera.k_matrix();
        return calib::write_camera_storage(
            path,
            &StoredCamera {
                width_px: camera.width_px as i32,
                height_px: camera.height_px as i32,
                k,
                distortion: camera.distortion.to_opencv().to_vec(),
                name: Some(camera.name.clone()),
                pixel_pitch_um: Some(camera.pixel_pitch_um),
                bit_depth: Some(camera.bit_depth as i32),
                rms_px,
            },
        )
        .map_err(SaveError::Cv);
    }
    let file = camera.to_file(rms_px).ok_or(SaveError::NotSquare {
        fx: camera.fx,
        fy: camera.fy,
    })?;
    let body = toml::to_string(&file).map_err(|e| SaveError::Io(e.to_string()))?;
    let comments: String = header.lines().map(|l| format!("# {l}\n")).collect();
    std::fs::write(path, format!("{comments}{body}"))
        .map_err(|e| SaveError::Io(format!("{}: {e}", path.display())))
}

/// Why a camera file cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    /// The TOML camera file has one focal length.
    #[error("fx = {fx} px and fy = {fy} px differ: a TOML camera file has one focal length; write .yaml instead")]
    NotSquare {
        /// fx (px).
        fx: f64,
        /// fy (px).
        fy: f64,
    },
    /// OpenCV's FileStorage failed.
    #[error(transparent)]
    Cv(CvError),
    /// Writing the file failed.
    #[error("cannot write the camera file: {0}")]
    Io(String),
}

impl SaveError {
    /// A non-square camera for TOML and a path that cannot be written are the user's.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Cv(e) => e.kind(),
            _ => ErrorKind::UserInput,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distorted NanoCam written as OpenCV YAML and read back: every value exact (OpenCV writes
    /// doubles with 17 significant digits); and a TOML round trip likewise.
    #[test]
    fn a_camera_round_trips_through_yaml_and_toml_exactly() {
        let text = include_str!("../../camera-models/nanocam-c1u-distorted.toml");
        let mut cam = CameraModel::from_toml_str(text, "distorted").expect("test setup");
        cam.cx = 1_021.123_456_789_012_3;
        cam.fy = cam.fx * (1.0 + 1e-7);
        let dir = tempfile::tempdir().expect("test setup");
        let yaml = dir.path().join("cam.yaml");
        save_camera(&yaml, &cam, Some(0.0123), "").expect("test setup");
        let text = std::fs::read_to_string(&yaml).expect("test setup");
        assert!(text.starts_with("%YAML:1.0"), "{text}");
        assert!(text.contains("camera_matrix: !!opencv-matrix"), "{text}");
        let back = load_camera(&yaml).expect("test setup");
        assert_eq!(back.k_matrix(), cam.k_matrix());
        assert_eq!(back.distortion, cam.distortion);
        assert_eq!(
            (
                back.width_px,
                back.height_px,
                back.bit_depth,
                back.pixel_pitch_um,
                &back.name
            ),
            (
                cam.width_px,
                cam.height_px,
                cam.bit_depth,
                cam.pixel_pitch_um,
                &cam.name
            )
        );
        // TOML refuses fx != fy, and round-trips a square camera.
        let toml_path = dir.path().join("cam.toml");
        assert!(matches!(
            save_camera(&toml_path, &cam, None, ""),
            Err(SaveError::NotSquare { .. })
        ));
        cam.fy = cam.fx;
        save_camera(&toml_path, &cam, Some(0.02), "a header").expect("test setup");
        // The TOML file keeps the focal length in mm: fx comes back within rounding.
        let back = load_camera(&toml_path).expect("test setup");
        assert!((back.fx - cam.fx).abs() < 1e-9 * cam.fx);
        assert_eq!((back.cx, back.cy), (cam.cx, cam.cy));
        assert_eq!(back.distortion, cam.distortion);
    }

    /// A FileStorage file without `camera_matrix` is refused naming the key.
    #[test]
    fn a_yaml_file_without_its_matrix_names_the_key() {
        let dir = tempfile::tempdir().expect("test setup");
        let p = dir.path().join("bad.yml");
        std::fs::write(
            &p,
            "%YAML:1.0\n---\nimage_width: 2048\nimage_height: 1536\ndistortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n",
        )
        .expect("test setup");
        let e = load_camera(&p).expect_err("it fails");
        assert!(e.to_string().contains("camera_matrix"), "{e}");
        assert_eq!(e.kind(), ErrorKind::UserInput);
    }
}
