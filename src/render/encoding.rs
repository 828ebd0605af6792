//! Frames as the camera delivers them: RAW10 packed the MIPI CSI-2 way (four pixels in five
//! bytes: the four high bytes, bits 9..2 of each pixel in order, then one byte of their low bits,
//! pixel 0's in bits 1..0 up to pixel 3's in bits 7..6), RAW10 unpacked in a 16-bit little-endian
//! container, 16-bit PNG, and the on-board JPEG (8-bit: the 10-bit value scaled by 255 / max).
//! Raw files have no header: their size comes from the camera model.

use std::path::Path;

use image::{ImageBuffer, Luma};

use super::Frame;

/// How a frame file is encoded, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameEncoding {
    /// 16-bit grey PNG of the sensor's values (`.png`).
    Png,
    /// MIPI RAW10, four pixels in five bytes (`.raw10`).
    Raw10Packed,
    /// RAW10 unpacked, one little-endian u16 per pixel (`.raw`, `.raw16`).
    Raw10Unpacked,
    /// 8-bit JPEG (`.jpg`, `.jpeg`).
    Jpeg,
}

impl FrameEncoding {
    /// The encoding a path's extension names (case-insensitive); None for another extension.
    pub fn of_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Self::Png),
            "raw10" => Some(Self::Raw10Packed),
            "raw" | "raw16" => Some(Self::Raw10Unpacked),
            "jpg" | "jpeg" => Some(Self::Jpeg),
            _ => None,
        }
    }

    /// The extensions, for messages.
    pub const EXTENSIONS: &'static str = ".png, .raw10 (packed), .raw or .raw16 (16-bit), .jpg";
}

/// Why a frame cannot be encoded or decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EncodingError {
    /// RAW10 packs four pixels into five bytes: the width must be a multiple of 4.
    #[error("RAW10 packing needs a width that is a multiple of 4, not {width}")]
    Width {
        /// The frame's width.
        width: u32,
    },
    /// A value does not fit in 10 bits.
    #[error("pixel ({x}, {y}) holds {value}, more than RAW10's 1023")]
    Value {
        /// Column.
        x: u32,
        /// Row.
        y: u32,
        /// The value.
        value: u16,
    },
    /// A raw file's length is not the camera's frame.
    #[error("{bytes} bytes is not a {width} x {height} {what} frame ({expected} bytes)")]
    Length {
        /// The file's length.
        bytes: usize,
        /// The camera's width.
        width: u32,
        /// The camera's height.
        height: u32,
        /// Packed or 16-bit.
        what: &'static str,
        /// The length it should have.
        expected: usize,
    },
    /// An unpacked value above 10 bits (the container holds 16).
    #[error("16-bit raw sample {index} holds {value}, more than RAW10's 1023")]
    Container {
        /// The sample's index.
        index: usize,
        /// Its value.
        value: u16,
    },
}

/// The largest RAW10 value.
pub const RAW10_MAX: u16 = 1023;

/// Pack a frame as MIPI RAW10: per row, each group of four pixels as five bytes.
pub fn pack_raw10(frame: &Frame) -> Result<Vec<u8>, EncodingError> {
    let (w, h) = frame.dimensions();
    if !w.is_multiple_of(4) {
        return Err(EncodingError::Width { width: w });
    }
    let mut out = Vec::with_capacity(frame.as_raw().len() / 4 * 5);
    for (i, group) in frame.as_raw().chunks_exact(4).enumerate() {
        let mut low = 0u8;
        for (k, &v) in group.iter().enumerate() {
            if v > RAW10_MAX {
                let index = (4 * i + k) as u32;
                return Err(EncodingError::Value {
                    x: index % w,
                    y: index / w,
                    value: v,
                });
            }
            out.push((v >> 2) as u8);
            low |= ((v & 0b11) as u8) << (2 * k);
        }
        out.push(low);
    }
    debug_assert_eq!(out.len() as u64, u64::from(w) * u64::from(h) / 4 * 5);
    Ok(out)
}

/// Unpack a MIPI RAW10 frame of `width` x `height` (width a multiple of 4).
pub fn unpack_raw10(bytes: &[u8], width: u32, height: u32) -> Result<Frame, EncodingError> {
    if !width.is_multiple_of(4) {
        return Err(EncodingError::Width { width });
    }
    let pixels = width as usize * height as usize;
    let expected = pixels / 4 * 5;
    if bytes.len() != expected {
        return Err(EncodingError::Length {
            bytes: bytes.len(),
            width,
            height,
            what: "packed RAW10",
            expected,
        });
    }
    let mut data = Vec::with_capacity(pixels);
    for group in bytes.chunks_exact(5) {
        let low = group[4];
        for (k, &high) in group[..4].iter().enumerate() {
            data.push((u16::from(high) << 2) | u16::from((low >> (2 * k)) & 0b11));
        }
    }
    Ok(
        ImageBuffer::<Luma<u16>, Vec<u16>>::from_raw(width, height, data)
            .expect("width x height samples"),
    )
}

/// A frame as RAW10 unpacked: one little-endian u16 per pixel, row by row.
pub fn to_raw16(frame: &Frame) -> Vec<u8> {
    frame
        .as_raw()
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

/// A RAW10 frame unpacked in a 16-bit little-endian container; values above 1023 are an error
/// (a frame scaled to 16 bits is not RAW10).
pub fn from_raw16(bytes: &[u8], width: u32, height: u32) -> Result<Frame, EncodingError> {
    let pixels = width as usize * height as usize;
    if bytes.len() != 2 * pixels {
        return Err(EncodingError::Length {
            bytes: bytes.len(),
            width,
            height,
            what: "16-bit raw",
            expected: 2 * pixels,
        });
    }
    let data: Vec<u16> = bytes
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect();
    if let Some((index, &value)) = data.iter().enumerate().find(|(_, &v)| v > RAW10_MAX) {
        return Err(EncodingError::Container { index, value });
    }
    Ok(
        ImageBuffer::<Luma<u16>, Vec<u16>>::from_raw(width, height, data)
            .expect("width x height samples"),
    )
}

/// The 8-bit image the camera's JPEG encoder takes: each value times 255 / `max_dn`, rounded.
pub fn to_8bit(frame: &Frame, max_dn: u16) -> image::GrayImage {
    let scale = 255.0 / f64::from(max_dn.max(1));
    let data = frame
        .as_raw()
        .iter()
        .map(|&v| (f64::from(v) * scale).round().min(255.0) as u8)
        .collect();
    image::GrayImage::from_raw(frame.width(), frame.height(), data).expect("same size")
}

/// An 8-bit image back on the sensor's scale: each value times `max_dn` / 255, rounded.
pub fn from_8bit(image: &image::GrayImage, max_dn: u16) -> Frame {
    let scale = f64::from(max_dn) / 255.0;
    let data = image
        .as_raw()
        .iter()
        .map(|&v| (f64::from(v) * scale).round() as u16)
        .collect();
    ImageBuffer::from_raw(image.width(), image.height(), data).expect("same size")
}

/// The frame as a JPEG at `quality` (1 to 100) of its 8-bit image.
pub fn encode_jpeg(frame: &Frame, max_dn: u16, quality: u8) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let eight = to_8bit(frame, max_dn);
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality.clamp(1, 100))
        .encode_image(&eight)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The MIPI CSI-2 byte order, written out by hand for four values: 0x3FF, 0x000, 0x155 and
    /// 0x2AA are high bytes 0xFF, 0x00, 0x55, 0xAA and low bits 11, 00, 01, 10 from pixel 0 up,
    /// the fifth byte 0b10_01_00_11.
    #[test]
    fn raw10_packs_as_the_mipi_spec_says() {
        let frame = Frame::from_raw(4, 1, vec![0x3FF, 0x000, 0x155, 0x2AA]).expect("4 x 1");
        let packed = pack_raw10(&frame).expect("packs");
        assert_eq!(packed, vec![0xFF, 0x00, 0x55, 0xAA, 0b1001_0011]);
        assert_eq!(unpack_raw10(&packed, 4, 1).expect("unpacks"), frame);
    }

    /// Every 10-bit value survives both containers; widths, lengths and out-of-range values
    /// are errors that say so.
    #[test]
    fn raw_round_trips_and_errors() {
        let (w, h) = (8, 3);
        let frame = Frame::from_fn(w, h, |x, y| Luma([((x * 131 + y * 517) % 1024) as u16]));
        let packed = pack_raw10(&frame).expect("packs");
        assert_eq!(packed.len(), 30);
        assert_eq!(unpack_raw10(&packed, w, h).expect("unpacks"), frame);
        assert_eq!(from_raw16(&to_raw16(&frame), w, h).expect("16-bit"), frame);
        assert!(matches!(
            unpack_raw10(&packed[1..], w, h),
            Err(EncodingError::Length { expected: 30, .. })
        ));
        assert!(matches!(
            pack_raw10(&Frame::new(6, 1)),
            Err(EncodingError::Width { width: 6 })
        ));
        let mut high = frame.clone();
        high.put_pixel(5, 2, Luma([1024]));
        assert_eq!(
            pack_raw10(&high),
            Err(EncodingError::Value {
                x: 5,
                y: 2,
                value: 1024
            })
        );
        assert!(matches!(
            from_raw16(&to_raw16(&high), w, h),
            Err(EncodingError::Container {
                index: 21,
                value: 1024
            })
        ));
    }

    /// The 8-bit scale and back: within half an 8-bit step of the sensor's scale (2 DN of 1023).
    #[test]
    fn eight_bit_scaling_round_trips_within_a_step() {
        let frame = Frame::from_fn(16, 4, |x, y| Luma([((x * 64 + y * 7) % 1024) as u16]));
        let back = from_8bit(&to_8bit(&frame, 1023), 1023);
        for (a, b) in frame.as_raw().iter().zip(back.as_raw()) {
            assert!((i32::from(*a) - i32::from(*b)).abs() <= 2, "{a} {b}");
        }
    }
}
