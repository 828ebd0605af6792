//! `heliotwist project`: the projected edges of every rung for a static twist profile.

use anyhow::Context as _;
use heliotwist::analysis::project::project_blade;
use heliotwist::geometry::TwistProfile;

use super::{parse_twist_deg, CameraFlag, Context, JsonFlag};

/// `project`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Twist amplitude in degrees (the profile's peak differential twist), -90 to 90.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, default_value_t = 0.0, value_parser = parse_twist_deg)]
    twist_deg: f64,
    /// Twist profile along the span.
    #[arg(long, value_parser = super::named::<TwistProfile>(), default_value = "collective")]
    profile: TwistProfile,
    #[command(flatten)]
    camera: CameraFlag,
    #[command(flatten)]
    json: JsonFlag,
    /// Draw the camera's view of the edges and rungs, station marked, to a PNG (thesis Fig. 4.10).
    #[arg(long, value_name = "FILE.png")]
    plot: Option<std::path::PathBuf>,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = self.camera.apply(ctx.any_scenario()?)?;
        let cam = scenario.mounted_camera()?;
        let blade = scenario.deformed_blade(self.profile, self.twist_deg.to_radians());
        let station_m = scenario.station_m();
        let report = project_blade(&cam, &blade, station_m);
        if let Some(path) = &self.plot {
            heliotwist::viz::plot::camera_view(&cam, &blade, station_m)
                .save(path)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", report.to_table());
            if let Some(path) = &self.plot {
                println!("Camera view written to {}.", path.display());
            }
        }
        Ok(())
    }
}
