//! Video files through OpenCV's `videoio` (its FFmpeg backend on Debian: H.264, MJPEG, ...): frames
//! read as 8-bit grey with their timestamps, and written from 8-bit grey frames. The OpenCV objects
//! live inside each call.

use opencv::core::{Mat, Size};
use opencv::prelude::*;
use opencv::videoio::{VideoCapture, VideoWriter, CAP_ANY, CAP_PROP_FPS, CAP_PROP_POS_MSEC};

use super::CvError;

/// Read every frame of the video at `path` in order, each as 8-bit grey with its time (s, the
/// container's presentation time; the last time plus one frame where the container gives none
/// later than it), handing it to `visit`; `visit` returns false to stop. Returns
/// the number of frames read and the video's nominal frame rate (Hz; 0 when it gives none).
pub fn read_grey_frames(
    path: &std::path::Path,
    mut visit: impl FnMut(f64, image::GrayImage) -> bool,
) -> Result<(usize, f64), CvError> {
    let err = |op| move |e| CvError::from_cv(op, e);
    let name = path.to_string_lossy();
    let mut cap = VideoCapture::from_file(path, CAP_ANY).map_err(err("VideoCapture::open"))?;
    if !cap.is_opened().map_err(err("VideoCapture::isOpened"))? {
        return Err(CvError {
            operation: "VideoCapture::open",
            message: format!("{name}: not a video OpenCV can open"),
        });
    }
    let fps = cap.get(CAP_PROP_FPS).map_err(err("VideoCapture::get"))?;
    let (mut frame, mut grey) = (Mat::default(), Mat::default());
    let mut count = 0;
    let mut last_t = f64::NEG_INFINITY;
    while cap.read(&mut frame).map_err(err("VideoCapture::read"))? {
        if frame.empty() {
            break;
        }
        // The container's time; FFmpeg reports 0 for the last frames of some streams (those
        // flushed from the decoder), where the frame's index over the rate stands in.
        let pos = cap
            .get(CAP_PROP_POS_MSEC)
            .map_err(err("VideoCapture::get"))?
            / 1000.0;
        let t_s = if pos > last_t || fps <= 0.0 {
            pos
        } else {
            last_t + 1.0 / fps
        };
        last_t = t_s;
        if frame.channels() == 1 {
            frame.copy_to(&mut grey).map_err(err("copyTo"))?;
        } else {
            opencv::imgproc::cvt_color(&frame, &mut grey, opencv::imgproc::COLOR_BGR2GRAY, 0)
                .map_err(err("cvtColor"))?;
        }
        let (w, h) = (grey.cols() as u32, grey.rows() as u32);
        let bytes = grey.data_bytes().map_err(err("Mat::data_bytes"))?.to_vec();
        let image = image::GrayImage::from_raw(w, h, bytes).ok_or(CvError {
            operation: "VideoCapture::read",
            message: "a frame of unexpected size".into(),
        })?;
        count += 1;
        if !visit(t_s, image) {
            break;
        }
    }
    Ok((count, fps))
}

/// A video being written: 8-bit grey frames in, one size, encoded with a four-character codec
/// (e.g. "avc1" for H.264, "MJPG"); opened on the first frame.
pub struct GreyVideoWriter {
    path: std::path::PathBuf,
    code: i32,
    fourcc: String,
    fps: f64,
    writer: Option<VideoWriter>,
    /// Frames written so far.
    pub frames: usize,
}

impl GreyVideoWriter {
    /// A writer of `path` with codec `fourcc` at `fps` (nothing is opened until the first frame).
    pub fn new(path: &std::path::Path, fourcc: &str, fps: f64) -> Result<Self, CvError> {
        let c: Vec<char> = fourcc.chars().collect();
        if c.len() != 4 {
            return Err(CvError {
                operation: "VideoWriter::fourcc",
                message: format!("{fourcc:?}: a codec is four characters"),
            });
        }
        let code = VideoWriter::fourcc(c[0], c[1], c[2], c[3])
            .map_err(|e| CvError::from_cv("VideoWriter::fourcc", e))?;
        Ok(Self {
            path: path.to_path_buf(),
            code,
            fourcc: fourcc.to_string(),
            fps,
            writer: None,
            frames: 0,
        })
    }

    /// Append a frame.
    pub fn write(&mut self, image: &image::GrayImage) -> Result<(), CvError> {
        let err = |op| move |e| CvError::from_cv(op, e);
        let (w, h) = (image.width() as i32, image.height() as i32);
        if self.writer.is_none() {
            let wr = VideoWriter::new(&self.path, self.code, self.fps, Size::new(w, h), true)
                .map_err(err("VideoWriter::open"))?;
            if !wr.is_opened().map_err(err("VideoWriter::isOpened"))? {
                return Err(CvError {
                    operation: "VideoWriter::open",
                    message: format!(
                        "{}: codec {} not available",
                        self.path.display(),
                        self.fourcc
                    ),
                });
            }
            self.writer = Some(wr);
        }
        let grey = Mat::new_rows_cols_with_data(h, w, image.as_raw()).map_err(err("Mat::new"))?;
        let mut bgr = Mat::default();
        opencv::imgproc::cvt_color(&grey, &mut bgr, opencv::imgproc::COLOR_GRAY2BGR, 0)
            .map_err(err("cvtColor"))?;
        if let Some(wr) = self.writer.as_mut() {
            wr.write(&bgr).map_err(err("VideoWriter::write"))?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Close the file; returns the frames written.
    pub fn finish(mut self) -> Result<usize, CvError> {
        if let Some(mut wr) = self.writer.take() {
            wr.release()
                .map_err(|e| CvError::from_cv("VideoWriter::release", e))?;
        }
        Ok(self.frames)
    }
}

/// Write `frames` (8-bit grey, all one size) to a video at `path` ([`GreyVideoWriter`]).
pub fn write_grey_video<'a>(
    path: &std::path::Path,
    fourcc: &str,
    fps: f64,
    frames: impl IntoIterator<Item = &'a image::GrayImage>,
) -> Result<usize, CvError> {
    let mut writer = GreyVideoWriter::new(path, fourcc, fps)?;
    for image in frames {
        writer.write(image)?;
    }
    writer.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frames written by OpenCV's writer read back by its reader, as H.264 (FFmpeg's libx264) and
    /// MJPEG: as many frames, their times at 1 / fps, their pixels within the codecs' loss.
    #[test]
    fn a_video_reads_back_what_was_written() {
        let dir = std::env::temp_dir().join(format!("heliotwist-video-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let frames: Vec<image::GrayImage> = (0..12)
            .map(|k| {
                image::GrayImage::from_fn(320, 240, |x, y| {
                    image::Luma([if x > 100 + 5 * k && y > 60 { 200 } else { 30 }])
                })
            })
            .collect();
        for (codec, file) in [("avc1", "v.mp4"), ("MJPG", "v.avi")] {
            let path = dir.join(file);
            assert_eq!(
                write_grey_video(&path, codec, 10.0, &frames).expect(codec),
                12
            );
            let mut back = Vec::new();
            let (n, fps) = read_grey_frames(&path, |t, f| {
                back.push((t, f));
                true
            })
            .expect("reads");
            assert_eq!(n, 12, "{codec}");
            assert!((fps - 10.0).abs() < 1e-6, "{codec}: {fps}");
            for (k, (t, f)) in back.iter().enumerate() {
                assert!(
                    (t - k as f64 / 10.0).abs() < 1e-3,
                    "{codec} frame {k}: t = {t}"
                );
                let diff: f64 = f
                    .as_raw()
                    .iter()
                    .zip(frames[k].as_raw())
                    .map(|(a, b)| (f64::from(*a) - f64::from(*b)).abs())
                    .sum::<f64>()
                    / f.as_raw().len() as f64;
                assert!(diff < 3.0, "{codec} frame {k}: mean |difference| {diff}");
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
