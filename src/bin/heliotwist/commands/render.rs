//! `heliotwist render`: one synthetic frame and its ground truth.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use heliotwist::experiment::frame::{render_scenario_frame_with, TwistSource};
use heliotwist::geometry::TwistProfile;
use heliotwist::render::encoding::FrameEncoding;
use heliotwist::render::filtered::PixelFilter;
use heliotwist::render::render_calibration_frame;
use heliotwist::render::truth::{write_encoded_frame, write_encoded_image, Encoded};

use super::{parse_twist_deg, Context, UsageError};

/// `render`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Twist amplitude of a static profile (deg), -90 to 90.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, default_value_t = 0.0, value_parser = parse_twist_deg)]
    twist_deg: f64,
    /// Static twist profile.
    #[arg(long, value_parser = super::named::<TwistProfile>(), default_value = "collective")]
    profile: TwistProfile,
    /// Rung angles of the dynamics model instead of a profile: JSON {"rung_angle_rad": [...]},
    /// one value per rung of blade.elements + 1.
    #[arg(long, value_name = "FILE.json", conflicts_with = "twist_deg")]
    state: Option<PathBuf>,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Render without noise (the rounded noiseless signal).
    #[arg(long)]
    no_noise: bool,
    /// Output frame, encoded by its extension: .png (16-bit), .raw10 (MIPI RAW10, packed),
    /// .raw or .raw16 (RAW10 in 16-bit little-endian), .jpg (the camera's 8-bit JPEG).
    #[arg(long, value_name = "FRAME.png")]
    out: PathBuf,
    /// JPEG quality (1 to 100) of a .jpg frame.
    #[arg(long, value_name = "Q", default_value_t = 90, value_parser = clap::value_parser!(u8).range(1..=100))]
    jpeg_quality: u8,
    /// Ground-truth JSON (default: FRAME.json beside the frame).
    #[arg(long, value_name = "FRAME.json")]
    truth: Option<PathBuf>,
    /// Write a dark frame instead (the sensor capped, the same exposure: the dark level, its noise
    /// and the hot pixels of `[render] hot_pixels`); no truth file.
    #[arg(long, conflicts_with_all = ["state", "flat_dn"])]
    dark: bool,
    /// Write a flat frame instead: a uniform light of DN above the dark level, with the noise and
    /// the fixed pattern (`[render] prnu_percent`, `hot_pixels`); no truth file.
    #[arg(long, value_name = "DN", conflicts_with = "state")]
    flat_dn: Option<f64>,
    /// Make the frame as a path tracer would instead: the blade on a grid of sub-pixels, blurred
    /// there by the PSF, each pixel reconstructed by this filter (box, blackman-harris: 1.5 px
    /// wide, mitchell: B = C = 1/3 over 2 px, gaussian: sigma 0.5 px over 1.5 px). A frame the
    /// measurement's pixel model did not assume, for checking its sigma (no stars, no fixed pattern).
    #[arg(long, value_parser = super::named::<PixelFilter>(), conflicts_with_all = ["dark", "flat_dn"])]
    pixel_filter: Option<PixelFilter>,
    /// Sub-pixels per pixel side for --pixel-filter (1 to 16).
    #[arg(long, value_name = "N", default_value_t = 4, requires = "pixel_filter")]
    supersample: usize,
    /// Also write an 8-bit preview PNG.
    #[arg(long, value_name = "FILE.png")]
    preview: Option<PathBuf>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = ctx.any_scenario()?;
        let out = &self.out;
        let Some(encoding) = FrameEncoding::of_path(out) else {
            return Err(UsageError(format!(
                "--out {}: the frame's extension names its encoding, one of {}",
                out.display(),
                FrameEncoding::EXTENSIONS
            ))
            .into());
        };
        let truth_path = self
            .truth
            .clone()
            .unwrap_or_else(|| out.with_extension("json"));
        for p in [Some(out), Some(&truth_path), self.preview.as_ref()]
            .into_iter()
            .flatten()
        {
            let dir = p
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            if !dir.is_dir() {
                return Err(UsageError(format!(
                    "{}: directory {} does not exist",
                    p.display(),
                    dir.display()
                ))
                .into());
            }
        }
        let encoded = |max_dn: u16| match encoding {
            FrameEncoding::Png => Encoded::Png,
            FrameEncoding::Raw10Packed => Encoded::Raw10Packed,
            FrameEncoding::Raw10Unpacked => Encoded::Raw10Unpacked,
            FrameEncoding::Jpeg => Encoded::Jpeg {
                max_dn,
                quality: self.jpeg_quality,
            },
        };
        if self.dark || self.flat_dn.is_some() {
            let level = self.flat_dn.unwrap_or(0.0);
            heliotwist::validate::check_positive("--flat-dn", if self.dark { 1.0 } else { level })?;
            let camera = scenario.camera_model()?;
            let scene = scenario.scene(camera.max_dn(), !self.no_noise);
            let frame = render_calibration_frame(&camera, &scene, level, self.seed);
            write_encoded_image(&frame, out, &encoded(camera.max_dn()))
                .map_err(|e| UsageError(e.to_string()))?;
            let what = if self.dark {
                "dark".to_string()
            } else {
                format!("flat ({level} DN)")
            };
            println!("wrote the {what} frame {}", out.display());
            return Ok(());
        }
        let source = match &self.state {
            Some(path) => TwistSource::StateFile(path.clone()),
            None => TwistSource::Profile {
                profile: self.profile,
                amplitude_deg: self.twist_deg,
            },
        };
        let image_name = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let rendered = render_scenario_frame_with(
            &scenario,
            &source,
            self.seed,
            !self.no_noise,
            &image_name,
            self.pixel_filter.map(|f| (f, self.supersample)),
        )
        .map_err(|e| UsageError(e.to_string()))?;
        let encoded = encoded(rendered.scene.sensor.max_dn);
        write_encoded_frame(&rendered.frame, &rendered.truth, out, &truth_path, &encoded)
            .map_err(|e| UsageError(e.to_string()))?;
        if let Some(p) = &self.preview {
            heliotwist::render::preview(&rendered.frame, rendered.scene.sensor.max_dn)
                .save(p)
                .with_context(|| format!("writing {}", p.display()))?;
        }
        println!(
            "wrote {} and {} (station {:.2} m, true differential twist {:.4} deg)",
            out.display(),
            truth_path.display(),
            rendered.truth.station.span_m,
            rendered.truth.station.true_differential_twist_deg
        );
        Ok(())
    }
}
