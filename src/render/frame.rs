//! The frame type and its 8-bit preview.

use image::{ImageBuffer, Luma};

/// A frame: 16-bit samples holding the sensor's `bit_depth`-bit values.
pub type Frame = ImageBuffer<Luma<u16>, Vec<u16>>;

/// An 8-bit preview of a frame (linear, full scale = the sensor's maximum).
pub fn preview(frame: &Frame, max_dn: u16) -> image::GrayImage {
    let scale = 255.0 / max_dn.max(1) as f64;
    image::GrayImage::from_fn(frame.width(), frame.height(), |x, y| {
        Luma([((frame.get_pixel(x, y).0[0] as f64) * scale)
            .round()
            .min(255.0) as u8])
    })
}
