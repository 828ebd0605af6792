//! The sensor's fixed pattern applied to a frame's pixels: the pixels' response non-uniformity
//! and the hot pixels ([`super::scene::FixedPattern`]), keyed by the pattern's own seed so every
//! frame of one sensor carries the same pattern.

use super::noise::{counter_bits, normal_from_bits};
use super::{Rect, Scene};

/// Stream of the pixels' response deviates.
const STREAM_PRNU: u64 = 4;
/// Stream of the hot-pixel draws.
const STREAM_HOT: u64 = 5;

/// The sensor's fixed pattern ([`super::scene::FixedPattern`]) over the pixels of `clips` of a
/// frame `w` wide: each pixel's value about the dark offset times its response, plus a hot pixel's
/// dark signal. Nothing is done for an inactive pattern (every earlier frame bit for bit).
pub(crate) fn fixed_pattern_into(scene: &Scene, clips: &[Rect], w: usize, data: &mut [u16]) {
    let p = scene.fixed_pattern;
    if !p.is_active() {
        return;
    }
    let sensor = scene.sensor;
    let n = data.len().max(1) as f64;
    let hot_fraction = (p.hot_pixels / n).clamp(0.0, 1.0);
    for c in clips {
        let (x0, x1) = (c.x0 as usize, (c.x0 + c.width) as usize);
        for v in c.y0 as usize..(c.y0 + c.height) as usize {
            let start = v * w + x0;
            for (k, px) in data[start..v * w + x1].iter_mut().enumerate() {
                let i = start + k;
                let value = *px as f64 - sensor.dark_offset_dn;
                let gain = 1.0
                    + p.prnu_rms * normal_from_bits(counter_bits(p.seed, STREAM_PRNU, i as u64));
                let hot_bits = counter_bits(p.seed, STREAM_HOT, i as u64);
                let hot = if unit(hot_bits) < hot_fraction {
                    p.hot_pixel_dn * (0.5 + unit(hot_bits.rotate_left(32)))
                } else {
                    0.0
                };
                *px = sensor.quantise(sensor.dark_offset_dn + value * gain + hot);
            }
        }
    }
}

/// 53 of a draw's bits as a number in [0, 1).
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::FixedPattern;

    fn scene(p: FixedPattern) -> Scene {
        let mut s = Scene::thesis(1023);
        s.noise = false;
        s.fixed_pattern = p;
        s
    }

    /// Hot pixels: their count over a 2048 x 1536 dark frame within 4 sigma of the binomial mean
    /// (1000 +/- 126), each between 0.5 and 1.5 of the typical signal; the response deviates' RMS
    /// within 1 % of 2 % over a uniform 500 DN frame (3.1 M pixels: the RMS's own scatter is
    /// 0.04 %, the 1 DN rounding adds 0.06 % in quadrature).
    #[test]
    fn hot_pixels_and_response_follow_their_statistics() {
        let s = scene(FixedPattern {
            prnu_rms: 0.0,
            hot_pixels: 1000.0,
            hot_pixel_dn: 300.0,
            seed: 3,
        });
        let (w, h) = (2048usize, 1536usize);
        let full = Rect {
            x0: 0,
            y0: 0,
            width: w as u32,
            height: h as u32,
        };
        let mut data = vec![20u16; w * h];
        fixed_pattern_into(&s, &[full], w, &mut data);
        let hot: Vec<u16> = data.iter().copied().filter(|v| *v > 20).collect();
        assert!(
            (hot.len() as f64 - 1000.0).abs() < 4.0 * 1000f64.sqrt(),
            "{} hot",
            hot.len()
        );
        assert!(hot.iter().all(|v| (20 + 150..=20 + 450).contains(v)));
        let s = scene(FixedPattern {
            prnu_rms: 0.02,
            hot_pixels: 0.0,
            hot_pixel_dn: 0.0,
            seed: 3,
        });
        let mut data = vec![520u16; w * h];
        fixed_pattern_into(&s, &[full], w, &mut data);
        let n = data.len() as f64;
        let rms = (data
            .iter()
            .map(|v| ((*v as f64 - 520.0) / 500.0).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!((rms / 0.02 - 1.0).abs() < 0.01, "{rms}");
        // The same seed, the same pattern; a window gets the whole frame's values.
        let mut window = vec![520u16; w * h];
        let rect = Rect {
            x0: 100,
            y0: 200,
            width: 50,
            height: 30,
        };
        fixed_pattern_into(&s, &[rect], w, &mut window);
        assert_eq!(window[200 * w + 120], data[200 * w + 120]);
    }
}
