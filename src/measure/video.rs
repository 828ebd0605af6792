//! Frames from a video file (OpenCV's `videoio`, [`crate::cv::video`]): each decoded to 8-bit grey
//! and put back on the sensor's scale of `max_dn`, as the camera's JPEGs are.

use crate::cv::CvError;
use crate::render::encoding::from_8bit;
use crate::render::Frame;

/// The extensions read as video.
pub const VIDEO_EXTENSIONS: [&str; 5] = ["mp4", "avi", "mkv", "mov", "webm"];

/// Whether `path` names a video by its extension.
pub fn is_video(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| VIDEO_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// Every frame of the video in order with its time (s), on the sensor's scale; `visit` returns
/// false to stop. Returns the frames read and the nominal frame rate (Hz).
pub fn read_video_frames(
    path: &std::path::Path,
    max_dn: u16,
    mut visit: impl FnMut(f64, Frame) -> bool,
) -> Result<(usize, f64), CvError> {
    crate::cv::video::read_grey_frames(path, |t, grey| visit(t, from_8bit(&grey, max_dn)))
}
