//! Seeded random numbers and the 10-bit sensor model.
//!
//! The generator is `rand_xoshiro`'s xoshiro256++ seeded through SplitMix64 (Blackman and Vigna),
//! so a seed gives the same frame bit for bit on every machine (a test checks the stream against
//! the algorithm as published). Gaussian deviates for the sensor come from a 65 536-entry
//! inverse-CDF table of the standard normal (16 random bits each, four per 64-bit draw; the table
//! spans +/-4.3 sigma and has the normal's variance to 1e-4); `Rng::normal` (polar Box-Muller) is
//! there for everything else. Sky pixels (no signal) draw from a 4096-entry inverse-CDF table of the
//! quantised dark level, five pixels per 64-bit draw: that is what keeps a full 2048 x 1536 frame
//! within a few ms.
//!
//! A frame's pixel noise is counter-based ([`counter_bits`]): each pixel's random bits are a hash of
//! (seed, stream, pixel index), not the next draw of a sequence, so any window of a frame renders
//! bit for bit as that window of the full frame, in any order.

use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// xoshiro256++ with the sensor's fast normal deviates on top.
#[derive(Debug, Clone)]
pub struct Rng {
    inner: Xoshiro256PlusPlus,
    spare: Option<f64>,
    pool: u64,
    pool_left: u32,
}

/// Quantiles of the standard normal at (k + 0.5) / 65536, k = 0 .. 65535.
fn normal_table() -> &'static [f64] {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (0..65536)
            .map(|k| inverse_normal_cdf((k as f64 + 0.5) / 65536.0))
            .collect()
    })
}

/// The standard normal quantile (Acklam's rational approximation, relative error < 1.2e-9).
pub fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let lo = 0.02425;
    if p < lo {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - lo {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -inverse_normal_cdf(1.0 - p)
    }
}

/// 64 random bits for `index` of `stream` under `seed`: SplitMix64's finaliser (Steele, Lea and
/// Flood 2014) of a Weyl combination of the three. Stateless, so a pixel's noise does not depend on
/// which other pixels were drawn before it.
pub fn counter_bits(seed: u64, stream: u64, index: u64) -> u64 {
    let mut z = seed
        .wrapping_mul(0xD1B5_4A32_D192_ED03)
        .wrapping_add(stream.wrapping_mul(0xAEF1_7502_108E_F2D9))
        .wrapping_add(index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A standard normal deviate from 16 random bits (the 65 536-entry inverse-CDF table).
pub fn normal_from_bits(bits: u64) -> f64 {
    normal_table()[(bits & 0xFFFF) as usize]
}

impl Rng {
    /// Seed through SplitMix64.
    pub fn new(seed: u64) -> Self {
        Self {
            inner: Xoshiro256PlusPlus::seed_from_u64(seed),
            spare: None,
            pool: 0,
            pool_left: 0,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal deviate from the 65 536-entry inverse-CDF table (fast; +/-4.3 sigma).
    pub fn fast_normal(&mut self) -> f64 {
        if self.pool_left == 0 {
            self.pool = self.next_u64();
            self.pool_left = 4;
        }
        self.pool_left -= 1;
        let k = (self.pool & 0xFFFF) as usize;
        self.pool >>= 16;
        normal_table()[k]
    }

    /// Standard normal deviate (polar Box-Muller).
    pub fn normal(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let m = (-2.0 * s.ln() / s).sqrt();
                self.spare = Some(v * m);
                return u * m;
            }
        }
    }
}

/// The sensor's noise and quantisation (the default operating point of issue 4: membrane about
/// 600 DN, sky at the 20 DN dark offset, 2 DN read noise, shot noise at 10 e-/DN).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorNoise {
    /// Conversion gain (electrons per DN): shot noise has variance signal_DN / gain in DN^2.
    pub gain_e_per_dn: f64,
    /// Read noise (DN rms).
    pub read_noise_dn: f64,
    /// Dark offset added to every pixel (DN).
    pub dark_offset_dn: f64,
    /// Largest output value, 2^bits - 1 (DN).
    pub max_dn: u16,
}

impl SensorNoise {
    /// Variance of a pixel's value before quantisation (DN^2) for a mean signal (DN above dark).
    pub fn variance_dn2(&self, signal_dn: f64) -> f64 {
        signal_dn.max(0.0) / self.gain_e_per_dn + self.read_noise_dn * self.read_noise_dn
    }

    /// One noisy, quantised pixel value.
    pub fn sample(&self, signal_dn: f64, rng: &mut Rng) -> u16 {
        self.sample_with(signal_dn, rng.fast_normal())
    }

    /// One noisy, quantised pixel value for a given standard normal deviate `z`.
    pub fn sample_with(&self, signal_dn: f64, z: f64) -> u16 {
        let mean = self.dark_offset_dn + signal_dn.max(0.0);
        let v = mean + self.variance_dn2(signal_dn).sqrt() * z;
        self.quantise(v)
    }

    /// Round (half up) and clip to [0, max]. Truncating `v + 0.5` avoids a libm call per pixel.
    pub fn quantise(&self, v: f64) -> u16 {
        let q = v + 0.5;
        if q.is_nan() || q < 0.0 {
            0
        } else if q >= self.max_dn as f64 {
            self.max_dn
        } else {
            q as u16
        }
    }

    /// The inverse-CDF table of a sky pixel (signal 0): entry k is the value whose CDF interval
    /// contains (k + 0.5) / 4096.
    pub fn sky_table(&self) -> Vec<u16> {
        let sd = self.read_noise_dn.max(1e-9);
        let mean = self.dark_offset_dn;
        let lo = (mean - 8.0 * sd).floor().max(0.0) as i64;
        let hi = (mean + 8.0 * sd).ceil().min(self.max_dn as f64) as i64;
        // CDF of the rounded value at v + 0.5.
        let cdf = |v: i64| -> f64 {
            if v >= self.max_dn as i64 {
                1.0
            } else {
                0.5 * (1.0 + libm::erf((v as f64 + 0.5 - mean) / (sd * std::f64::consts::SQRT_2)))
            }
        };
        let mut table = Vec::with_capacity(4096);
        let mut v = lo;
        for k in 0..4096 {
            let p = (k as f64 + 0.5) / 4096.0;
            while v < hi && cdf(v) < p {
                v += 1;
            }
            table.push(v.clamp(0, self.max_dn as i64) as u16);
        }
        table
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Normal deviates: mean 0 and variance 1 within 5 standard errors over 200 000 draws.
    #[test]
    fn normal_deviates_have_unit_variance() {
        let mut rng = Rng::new(7);
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let x = rng.normal();
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the variance.
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.015,
            "{mean} {var}"
        );
    }

    /// The normal table's variance matches 1 to 1e-3 (its tails stop at 4.3 sigma) and its quantiles
    /// invert erf.
    #[test]
    fn normal_table_is_a_normal() {
        let t = normal_table();
        let var = t.iter().map(|x| x * x).sum::<f64>() / t.len() as f64;
        assert!((var - 1.0).abs() < 1e-3, "{var}");
        for p in [0.001, 0.1, 0.5, 0.8, 0.999] {
            let x = inverse_normal_cdf(p);
            assert!(
                (0.5 * (1.0 + libm::erf(x / std::f64::consts::SQRT_2)) - p).abs() < 1e-6,
                "{p}"
            );
        }
    }

    /// The counter generator's bits are uniform: each of the 64 bits is set in half of 100 000
    /// draws within 5 standard errors (0.0079), consecutive indices are uncorrelated, and a change
    /// of seed or stream changes the stream.
    #[test]
    fn counter_bits_are_uniform_and_keyed() {
        let n = 100_000u64;
        let mut ones = [0u64; 64];
        let mut lag = 0.0;
        let mut prev = 0.0;
        for i in 0..n {
            let b = counter_bits(3, 1, i);
            for (k, o) in ones.iter_mut().enumerate() {
                *o += (b >> k) & 1;
            }
            let u = (b >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            lag += u * prev;
            prev = u;
        }
        for o in ones {
            assert!((o as f64 / n as f64 - 0.5).abs() < 0.0079, "{o}");
        }
        // Lag-1 correlation of uniforms: standard error 1/sqrt(n) times var(u) = 1/12.
        assert!((lag / n as f64).abs() < 5.0 / (12.0 * (n as f64).sqrt()));
        assert_ne!(counter_bits(3, 1, 7), counter_bits(4, 1, 7));
        assert_ne!(counter_bits(3, 1, 7), counter_bits(3, 2, 7));
    }

    /// The stream is xoshiro256++ seeded by SplitMix64 as Blackman and Vigna publish them
    /// (prng.di.unimi.it), written out here independently of the crate that generates it.
    #[test]
    fn stream_is_published_xoshiro256plusplus() {
        fn reference(seed: u64, n: usize) -> Vec<u64> {
            let mut z = seed;
            let mut splitmix = || {
                z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut x = z;
                x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                x ^ (x >> 31)
            };
            let mut s = [splitmix(), splitmix(), splitmix(), splitmix()];
            (0..n)
                .map(|_| {
                    let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
                    let t = s[1] << 17;
                    s[2] ^= s[0];
                    s[3] ^= s[1];
                    s[1] ^= s[2];
                    s[0] ^= s[3];
                    s[2] ^= t;
                    s[3] = s[3].rotate_left(45);
                    out
                })
                .collect()
        }
        for seed in [0, 1, 7, u64::MAX] {
            let mut rng = Rng::new(seed);
            let ours: Vec<u64> = (0..1000).map(|_| rng.next_u64()).collect();
            assert_eq!(ours, reference(seed, 1000), "seed {seed}");
        }
    }
}
