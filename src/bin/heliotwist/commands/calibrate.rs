//! `heliotwist calibrate`: the camera's roll, yaw and tilt on its mount, from frames of a blade in
//! a known state.

use std::path::PathBuf;

use anyhow::Context as _;
use heliotwist::calibrate::mount::{
    Combined, MountCalibrator, MountEstimate, MountFit, ReferenceTwist,
};
use heliotwist::geometry::TwistProfile;
use heliotwist::measure::read_camera_frame;
use heliotwist::scenario::MountFragment;

use super::{parse_twist_deg, Context, JsonFlag, UsageError};

/// `calibrate`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Frames of the reference blade (at rest, in the state the reference flags give), from the
    /// camera to calibrate.
    #[arg(required = true, value_name = "FRAME.png")]
    frames: Vec<PathBuf>,
    /// The reference's known twist amplitude (deg), drawn as `render --twist-deg` draws it; 0: a
    /// settled, untwisted blade. The yaw is found only against a known twist (a yaw and a twist
    /// growing from the root look the same in one frame).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, default_value_t = 0.0, value_parser = parse_twist_deg)]
    reference_twist_deg: f64,
    /// The reference twist's profile.
    #[arg(long, value_parser = super::named::<TwistProfile>(), default_value = "collective")]
    reference_profile: TwistProfile,
    /// Hold these at the scenario's values instead of fitting them (comma-separated: roll, yaw,
    /// tilt).
    #[arg(long, value_name = "PARAMS", value_delimiter = ',', value_parser = ["roll", "yaw", "tilt"])]
    hold: Vec<String>,
    #[command(flatten)]
    json: JsonFlag,
    /// Write a scenario fragment (`[camera] roll_deg, yaw_deg, tilt_deg`) that `--config` accepts.
    #[arg(long, value_name = "FILE.toml")]
    out: Option<PathBuf>,
}

#[derive(serde::Serialize)]
struct FrameMount {
    frame: String,
    #[serde(flatten)]
    estimate: MountEstimate,
}

#[derive(serde::Serialize)]
struct Output {
    roll_deg: f64,
    roll_sigma_deg: f64,
    yaw_deg: f64,
    yaw_sigma_deg: f64,
    tilt_deg: f64,
    tilt_sigma_deg: f64,
    /// The same yaw as a principal-point shift (px): what one frame cannot tell it from.
    yaw_as_principal_point_px: f64,
    fitted: MountFit,
    frames: Vec<FrameMount>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let s = ctx.scenario()?;
        let camera = s.mounted_camera()?;
        let (w, h, max_dn, fx) = (
            camera.model.width_px,
            camera.model.height_px,
            camera.model.max_dn(),
            camera.model.fx,
        );
        // With a lens focus, the defocused edges' own locator.
        let mut calibrator = MountCalibrator::new(camera, s.blade.chord_m, s.coning())
            .for_scene(&s.scene(max_dn, true), &s.blade_geometry());
        let held = |p: &str| self.hold.iter().any(|h| h == p);
        calibrator.fit = MountFit {
            roll: !held("roll"),
            yaw: !held("yaw"),
            tilt: !held("tilt"),
        };
        calibrator.reference = ReferenceTwist {
            profile: self.reference_profile,
            amplitude_rad: self.reference_twist_deg.to_radians(),
        };
        let mut frames = Vec::new();
        for path in &self.frames {
            let frame = read_camera_frame(path, w, h, max_dn)?;
            let estimate = calibrator
                .estimate(&frame)
                .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
            frames.push(FrameMount {
                frame: path.display().to_string(),
                estimate,
            });
        }
        let combine = |f: fn(&MountEstimate) -> (f64, f64)| {
            let v: Vec<(f64, f64)> = frames.iter().map(|x| f(&x.estimate)).collect();
            Combined::of(&v)
        };
        let (Some(roll), Some(yaw), Some(tilt)) = (
            combine(|e| (e.roll_deg, e.roll_sigma_deg)),
            combine(|e| (e.yaw_deg, e.yaw_sigma_deg)),
            combine(|e| (e.tilt_deg, e.tilt_sigma_deg)),
        ) else {
            return Err(UsageError("no frame to calibrate from".into()).into());
        };
        if let Some(path) = &self.out {
            // What is known of each angle after the fit: its sigma, or the scenario's own where
            // it was held; the principal point is absorbed by the yaw and the tilt when both are
            // fitted.
            let c = &s.camera;
            let known =
                |p: &str, fitted: f64, scenario: f64| if held(p) { scenario } else { fitted };
            let principal_point = if held("yaw") || held("tilt") {
                c.principal_point_sigma_px
            } else {
                0.0
            };
            let comment = format!(
                "# Written by `heliotwist calibrate` from {} frame(s) of a reference blade ({} deg {:?}):\n\
                 # the camera's mount, roll {:.5} +/- {:.5}, yaw {:.5} +/- {:.5}, tilt {:.5} +/- {:.5} deg.\n\
                 # Pass with --config (other keys keep their defaults). The sigmas feed the\n\
                 # measurement's systematic_sigma_deg; the principal point is absorbed by the yaw and the tilt.\n",
                frames.len(),
                self.reference_twist_deg,
                self.reference_profile,
                roll.value_deg,
                roll.sigma_deg,
                yaw.value_deg,
                yaw.sigma_deg,
                tilt.value_deg,
                tilt.sigma_deg,
            );
            let text = MountFragment {
                angles_deg: [roll.value_deg, yaw.value_deg, tilt.value_deg],
                sigmas_deg: [
                    known("roll", roll.sigma_deg, c.roll_sigma_deg),
                    known("yaw", yaw.sigma_deg, c.yaw_sigma_deg),
                    known("tilt", tilt.sigma_deg, c.tilt_sigma_deg),
                ],
                principal_point_sigma_px: principal_point,
            }
            .to_toml(&comment);
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        }
        let out = Output {
            roll_deg: roll.value_deg,
            roll_sigma_deg: roll.sigma_deg,
            yaw_deg: yaw.value_deg,
            yaw_sigma_deg: yaw.sigma_deg,
            tilt_deg: tilt.value_deg,
            tilt_sigma_deg: tilt.sigma_deg,
            yaw_as_principal_point_px: -fx * yaw.value_deg.to_radians().tan(),
            fitted: calibrator.fit,
            frames,
        };
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&out)?);
        } else {
            print_table(&out);
            if let Some(path) = &self.out {
                println!("wrote {} (use it with --config)", path.display());
            }
        }
        Ok(())
    }
}

fn print_table(out: &Output) {
    println!(
        "camera mount from {} frame(s) of the reference blade:",
        out.frames.len()
    );
    println!(
        "  roll  {:.5} +/- {:.5} deg",
        out.roll_deg, out.roll_sigma_deg
    );
    println!(
        "  yaw   {:.5} +/- {:.5} deg (or a principal point {:+.2} px sideways: one frame cannot tell them apart)",
        out.yaw_deg, out.yaw_sigma_deg, out.yaw_as_principal_point_px
    );
    println!(
        "  tilt  {:.5} +/- {:.5} deg",
        out.tilt_deg, out.tilt_sigma_deg
    );
    for f in &out.frames {
        let e = &f.estimate;
        println!(
            "  {}: roll {:.5}, yaw {:.5}, tilt {:.5} deg ({} rows, residual {:.3} px, roll-yaw correlation {:.2})",
            f.frame, e.roll_deg, e.yaw_deg, e.tilt_deg, e.rows, e.residual_px, e.correlation[0][1]
        );
    }
}
