//! Dark-frame and flat-field correction of a raw frame, as the camera's frames are calibrated
//! before they are measured: `out = dark_offset + (raw - dark) g`, with the per-pixel gain
//! `g = mean(flat - dark) / (flat - dark)`. A dark frame (the sensor capped, the same exposure)
//! carries the hot pixels and the dark signal's non-uniformity, which the subtraction removes; a
//! flat frame (uniform light) carries the pixels' response non-uniformity and the lens's
//! vignetting, which the gain removes. The result is on the sensor's scale again (`dark_offset_dn`
//! the black level), so the measurement's noise model still applies.

use crate::render::Frame;

/// Why a frame cannot be corrected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlatError {
    /// A calibration frame's size is not the frame's.
    #[error("the {which} frame is {width} x {height} px; the frame is {expected_width} x {expected_height}")]
    WrongSize {
        /// `dark` or `flat`.
        which: &'static str,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The frame's width.
        expected_width: u32,
        /// The frame's height.
        expected_height: u32,
    },
    /// The flat frame has no signal above the dark.
    #[error(
        "the flat frame's mean is {mean_dn:.1} DN above the dark: it needs light (at least 10 DN)"
    )]
    FlatWithoutLight {
        /// Its mean above the dark (DN).
        mean_dn: f64,
    },
}

impl FlatError {
    /// The calibration frames are the user's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        crate::validate::ErrorKind::UserInput
    }
}

/// Correct `raw` with an optional dark frame (else the constant `dark_offset_dn`) and an optional
/// flat frame. A pixel whose flat response is below a tenth of the mean (a dead pixel) keeps gain 1.
/// Values are rounded and clipped to `[0, max_dn]`.
pub fn correct(
    raw: &Frame,
    dark: Option<&Frame>,
    flat: Option<&Frame>,
    dark_offset_dn: f64,
    max_dn: u16,
) -> Result<Frame, FlatError> {
    for (which, f) in [("dark", dark), ("flat", flat)] {
        if let Some(f) = f {
            if f.dimensions() != raw.dimensions() {
                return Err(FlatError::WrongSize {
                    which,
                    width: f.width(),
                    height: f.height(),
                    expected_width: raw.width(),
                    expected_height: raw.height(),
                });
            }
        }
    }
    let dark_at = |i: usize| dark.map_or(dark_offset_dn, |d| d.as_raw()[i] as f64);
    let gain: Option<Vec<f64>> = match flat {
        None => None,
        Some(f) => {
            let response: Vec<f64> = (0..f.as_raw().len())
                .map(|i| f.as_raw()[i] as f64 - dark_at(i))
                .collect();
            let mean = response.iter().sum::<f64>() / response.len().max(1) as f64;
            if mean.is_nan() || mean < 10.0 {
                return Err(FlatError::FlatWithoutLight { mean_dn: mean });
            }
            Some(
                response
                    .iter()
                    .map(|r| if *r > 0.1 * mean { mean / r } else { 1.0 })
                    .collect(),
            )
        }
    };
    let pixels: Vec<u16> = raw
        .as_raw()
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let g = gain.as_ref().map_or(1.0, |g| g[i]);
            let out = dark_offset_dn + (*v as f64 - dark_at(i)) * g;
            out.round().clamp(0.0, max_dn as f64) as u16
        })
        .collect();
    match Frame::from_raw(raw.width(), raw.height(), pixels) {
        Some(f) => Ok(f),
        None => unreachable!("the buffer has the frame's pixels"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 x 1 frame: a hot pixel (dark 900) and a pixel of half response (flat 270 against 520
    /// for the others, dark 20) are corrected to the closed form.
    #[test]
    fn hot_and_weak_pixels_follow_the_closed_form() {
        let frame = |v: [u16; 4]| Frame::from_raw(4, 1, v.to_vec()).expect("4 pixels");
        let dark = frame([20, 900, 20, 20]);
        let flat = frame([520, 1400, 270, 520]);
        let raw = frame([320, 1000, 170, 20]);
        let out = correct(&raw, Some(&dark), Some(&flat), 20.0, 1023).expect("corrects");
        // Responses 500, 500, 250, 500: mean 437.5; gains 0.875, 0.875, 1.75, 0.875.
        assert_eq!(out.as_raw(), &[20 + 263, 20 + 88, 20 + 263, 20]);
        let e = correct(&raw, Some(&dark), Some(&dark), 20.0, 1023).expect_err("no light");
        assert!(matches!(e, FlatError::FlatWithoutLight { .. }), "{e}");
        let small = Frame::from_raw(2, 1, vec![0, 0]).expect("2 pixels");
        assert!(matches!(
            correct(&raw, Some(&small), None, 20.0, 1023),
            Err(FlatError::WrongSize { which: "dark", .. })
        ));
    }
}
