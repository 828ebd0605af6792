//! `heliotwist render-stars` and `heliotwist calibrate-stars`: a star field through the camera,
//! and the camera's roll, yaw and tilt on its mount from a frame of one.

use std::path::PathBuf;

use anyhow::Context as _;
use heliotwist::calibrate::stars::attitude_from_stars;
use heliotwist::measure::read_camera_frame;
use heliotwist::render::starfield::{render_star_frame, synthetic_catalog, Star};
use heliotwist::scenario::MountFragment;

use super::{Context, JsonFlag, UsageError};

/// `render-stars`'s flags.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Stars in the field (spread uniformly over the frame), 5 to 10000.
    #[arg(long, default_value_t = 40)]
    count: usize,
    /// Total signal of the faintest star (DN); the others log-uniform up to --max-dn.
    #[arg(long, default_value_t = 500.0)]
    min_dn: f64,
    /// Total signal of the brightest star (DN).
    #[arg(long, default_value_t = 5000.0)]
    max_dn: f64,
    /// Seed of the catalog (directions and signals) and, plus one, of the frame's noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The frame (16-bit PNG).
    #[arg(long, value_name = "FRAME.png")]
    out: PathBuf,
    /// The catalog: each star's direction in the blade frame N and its signal (JSON; default
    /// FRAME.stars.json beside the frame).
    #[arg(long, value_name = "CATALOG.json")]
    catalog: Option<PathBuf>,
}

impl RenderArgs {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        if !(5..=10_000).contains(&self.count) {
            return Err(
                UsageError(format!("--count: {} stars; allowed 5 to 10000", self.count)).into(),
            );
        }
        if !(self.min_dn > 0.0 && self.max_dn >= self.min_dn && self.max_dn.is_finite()) {
            return Err(UsageError(format!(
                "--min-dn {} / --max-dn {}: allowed 0 < min <= max (DN)",
                self.min_dn, self.max_dn
            ))
            .into());
        }
        let scenario = ctx.scenario()?;
        let camera = scenario.mounted_camera()?;
        let catalog = synthetic_catalog(
            &camera,
            self.count,
            20.0,
            (self.min_dn, self.max_dn),
            self.seed,
        );
        let scene = scenario.scene(camera.model.max_dn(), true);
        let frame = render_star_frame(&camera, &catalog, &scene, self.seed + 1);
        frame
            .save(&self.out)
            .with_context(|| format!("writing {}", self.out.display()))?;
        let catalog_path = self
            .catalog
            .unwrap_or_else(|| self.out.with_extension("stars.json"));
        std::fs::write(&catalog_path, serde_json::to_string_pretty(&catalog)?)
            .with_context(|| format!("writing {}", catalog_path.display()))?;
        println!(
            "wrote {} and {} ({} stars, through the scenario's mount: roll {} yaw {} tilt {} deg)",
            self.out.display(),
            catalog_path.display(),
            catalog.len(),
            scenario.camera.roll_deg,
            scenario.camera.yaw_deg,
            scenario.camera.tilt_deg
        );
        Ok(())
    }
}

/// `calibrate-stars`'s flags.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// A frame of the star field from the camera to calibrate (any encoding `measure` reads).
    #[arg(value_name = "FRAME.png")]
    frame: PathBuf,
    /// The stars' directions in the blade frame N (what `render-stars` writes; on board: the
    /// catalog turned by the vehicle's attitude and the root's angle).
    #[arg(long, value_name = "CATALOG.json")]
    catalog: PathBuf,
    /// How far from where the scenario's mount puts a star to look for it (px), 2 to 400.
    #[arg(long, default_value_t = 60.0)]
    search_px: f64,
    #[command(flatten)]
    json: JsonFlag,
    /// Write a scenario fragment (`[camera] roll_deg, yaw_deg, tilt_deg` and their sigmas).
    #[arg(long, value_name = "FILE.toml")]
    out: Option<PathBuf>,
}

impl CalibrateArgs {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        if !(2.0..=400.0).contains(&self.search_px) {
            return Err(UsageError(format!(
                "--search-px: {} px; allowed 2 to 400",
                self.search_px
            ))
            .into());
        }
        let scenario = ctx.scenario()?;
        let camera = scenario.mounted_camera()?;
        let m = &camera.model;
        let frame = read_camera_frame(&self.frame, m.width_px, m.height_px, m.max_dn())?;
        let text = std::fs::read_to_string(&self.catalog)
            .map_err(|e| UsageError(format!("cannot read {}: {e}", self.catalog.display())))?;
        let catalog: Vec<Star> = serde_json::from_str(&text)
            .map_err(|e| UsageError(format!("catalog {}: {e}", self.catalog.display())))?;
        let found = attitude_from_stars(&frame, &camera, &catalog, self.search_px)?;
        let deg = f64::to_degrees;
        if let Some(path) = &self.out {
            let comment = format!(
                "# Written by `heliotwist calibrate-stars` from {} of {} catalog stars in {}.\n\
                 # Pass with --config; the principal point is absorbed by the yaw and the tilt.\n",
                found.stars_used,
                found.stars_sought,
                self.frame.display(),
            );
            let text = MountFragment {
                angles_deg: [deg(found.roll_rad), deg(found.yaw_rad), deg(found.tilt_rad)],
                sigmas_deg: [
                    deg(found.sigma_rad[0]),
                    deg(found.sigma_rad[1]),
                    deg(found.sigma_rad[2]),
                ],
                principal_point_sigma_px: 0.0,
            }
            .to_toml(&comment);
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        }
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&found)?);
        } else {
            println!(
                "{} of {} catalog stars used (RMS {:.3} px)\nroll {:.5} +/- {:.5} deg\nyaw  {:.5} +/- {:.5} deg ({:.2} arcsec)\ntilt {:.5} +/- {:.5} deg",
                found.stars_used,
                found.stars_sought,
                found.rms_px,
                deg(found.roll_rad),
                deg(found.sigma_rad[0]),
                deg(found.yaw_rad),
                deg(found.sigma_rad[1]),
                deg(found.sigma_rad[1]) * 3600.0,
                deg(found.tilt_rad),
                deg(found.sigma_rad[2]),
            );
            if let Some(path) = &self.out {
                println!("wrote {}", path.display());
            }
        }
        Ok(())
    }
}
