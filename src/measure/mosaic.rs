//! A Bayer mosaic made measurable: the NanoCam C1U's RGGB frame (`render::scene::ColorFilter`)
//! turned into a monochrome-like frame before the pipeline, either by balancing each pixel by its
//! own channel's response (`(v - dark) / g + dark`: every pixel kept, its noise scaled by 1 / g)
//! or by OpenCV's demosaicing to grey (each channel interpolated, then 0.299 R + 0.587 G +
//! 0.114 B: smoother, but its interpolation spreads an edge over neighbouring pixels).

use std::borrow::Cow;

use crate::cv::{demosaic_rggb_to_grey, CvError};
use crate::render::scene::ColorFilter;
use crate::render::Frame;
use crate::validate::Named;

/// How a mosaic is made monochrome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MosaicMethod {
    /// Each pixel divided by its channel's response (about the dark offset).
    #[default]
    Balance,
    /// OpenCV's Bayer-to-grey demosaicing.
    OpenCv,
}

impl Named for MosaicMethod {
    const NAMES: &'static [(&'static str, Self)] =
        &[("balance", Self::Balance), ("opencv", Self::OpenCv)];
}

/// The frame a mosaic under `filter` gives the pipeline (a mono frame is borrowed as it is, not
/// copied), on the sensor's scale: `dark_offset_dn` the black level, `max_dn` the largest value
/// kept.
pub fn to_mono<'a>(
    frame: &'a Frame,
    filter: &ColorFilter,
    dark_offset_dn: f64,
    max_dn: u16,
    method: MosaicMethod,
) -> Result<Cow<'a, Frame>, CvError> {
    if *filter == ColorFilter::Mono {
        return Ok(Cow::Borrowed(frame));
    }
    let (w, h) = (frame.width() as usize, frame.height() as usize);
    let data = match method {
        MosaicMethod::Balance => {
            let max = f64::from(max_dn);
            let mut out = Vec::with_capacity(w * h);
            for (v, row) in frame.as_raw().chunks_exact(w).enumerate() {
                // The row's two channels, as reciprocals: a multiply per pixel.
                let inv = [1.0 / filter.gain(0, v), 1.0 / filter.gain(1, v)];
                out.extend(row.iter().enumerate().map(|(u, &x)| {
                    let balanced = (f64::from(x) - dark_offset_dn) * inv[u & 1] + dark_offset_dn;
                    // Rounded half up; `as` saturates a negative value at 0.
                    (balanced.min(max) + 0.5) as u16
                }));
            }
            out
        }
        MosaicMethod::OpenCv => demosaic_rggb_to_grey(frame.as_raw(), w, h)?,
    };
    Ok(Cow::Owned(
        Frame::from_raw(frame.width(), frame.height(), data).expect("same size"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A uniform scene seen through the mosaic: balancing gives the mono value back at every
    /// pixel (to the rounding); OpenCV's grey of a uniform mosaic is the channels' weighted mean,
    /// 0.299 R + 0.587 G + 0.114 B, away from the border (OpenCV's own formula, computed here).
    #[test]
    fn a_uniform_mosaic_balances_and_demosaics_as_the_formulas_say() {
        let filter = ColorFilter::Rggb {
            red: 0.4,
            green: 0.5,
            blue: 0.25,
        };
        let (dark, signal) = (20.0, 600.0);
        let mosaic = Frame::from_fn(16, 12, |u, v| {
            image::Luma([(dark + signal * filter.gain(u as usize, v as usize)).round() as u16])
        });
        let mono = to_mono(&mosaic, &filter, dark, 1023, MosaicMethod::Balance).expect("balance");
        assert!(mono
            .as_raw()
            .iter()
            .all(|&v| (f64::from(v) - 620.0).abs() <= 1.0));
        let grey = to_mono(&mosaic, &filter, dark, 1023, MosaicMethod::OpenCv).expect("opencv");
        let expected = 0.299 * (dark + 240.0) + 0.587 * (dark + 300.0) + 0.114 * (dark + 150.0);
        for v in 2..10 {
            for u in 2..14 {
                let g = f64::from(grey.get_pixel(u, v).0[0]);
                assert!(
                    (g - expected).abs() <= 1.0,
                    "({u}, {v}): {g} against {expected}"
                );
            }
        }
        assert_eq!(
            to_mono(
                &mosaic,
                &ColorFilter::Mono,
                dark,
                1023,
                MosaicMethod::Balance
            )
            .expect("mono")
            .into_owned(),
            mosaic
        );
    }
}
