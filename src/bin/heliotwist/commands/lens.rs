//! `heliotwist render-target` and `heliotwist calibrate-lens`: the lens calibrated on a planar
//! chessboard as labs calibrate cameras, and rendered views of one to check it against a truth.

use std::path::PathBuf;

use anyhow::Context as _;
use heliotwist::calibrate::lens::{calibrate_lens, LensCalibration};
use heliotwist::camera::storage::save_camera;
use heliotwist::measure::read_camera_frame;
use heliotwist::render::target::{
    calibration_views, render_checkerboard, Checkerboard, TargetLight,
};
use heliotwist::render::truth::{write_encoded_image, Encoded};

use super::{CameraFlag, Context, JsonFlag, UsageError};

/// The board's shape, `COLSxROWS` inner corners (OpenCV's pattern size).
fn parse_board(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("{text:?}: the board is COLSxROWS inner corners, e.g. 9x6");
    let (c, r) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok((
        c.trim().parse().map_err(|_| bad())?,
        r.trim().parse().map_err(|_| bad())?,
    ))
}

/// The chessboard's flags.
#[derive(Debug, Clone, clap::Args)]
pub struct BoardFlags {
    /// Inner corners of the chessboard, COLSxROWS (OpenCV's pattern size), 3 to 100 each. A size
    /// that does not match the board in the frames makes OpenCV's search slow (seconds per frame)
    /// before it reports the board not found.
    #[arg(long, value_name = "COLSxROWS", default_value = "17x12", value_parser = parse_board)]
    board: (u32, u32),
    /// The board's square size (mm).
    #[arg(long, value_name = "MM", default_value_t = 12.0)]
    square_mm: f64,
}

impl BoardFlags {
    fn board(&self) -> super::CmdResult<Checkerboard> {
        Ok(Checkerboard::new(
            self.board.0,
            self.board.1,
            self.square_mm * 1e-3,
            "--board / --square-mm",
        )?)
    }
}

/// `render-target`'s flags.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    #[command(flatten)]
    board: BoardFlags,
    #[command(flatten)]
    camera: CameraFlag,
    /// Number of views (3 to 40): the first frontal at the centre, the rest tilted 20-40 deg
    /// around the field.
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u32).range(3..=40))]
    views: u32,
    /// The steepest view's tilt (deg), 20 to 75: a long lens's principal point needs steep views.
    #[arg(long, value_name = "DEG", default_value_t = 55.0)]
    max_tilt_deg: f64,
    /// The board's distance from the camera (m).
    #[arg(long, value_name = "M", default_value_t = 2.0)]
    distance_m: f64,
    /// A white square's signal above the dark level (DN).
    #[arg(long, value_name = "DN", default_value_t = 600.0)]
    white_dn: f64,
    /// A black square's signal above the dark level (DN).
    #[arg(long, value_name = "DN", default_value_t = 40.0)]
    black_dn: f64,
    /// Noise seed of the first view (view k uses seed + k).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Render without noise.
    #[arg(long)]
    no_noise: bool,
    /// Folder for view-NN.png and truth.json (the camera, each pose and its true corners).
    #[arg(long, value_name = "DIR")]
    out_dir: PathBuf,
}

#[derive(serde::Serialize)]
struct TargetTruth {
    camera: heliotwist::camera::CameraModel,
    board: Checkerboard,
    light: TargetLight,
    views: Vec<ViewTruth>,
}

#[derive(serde::Serialize)]
struct ViewTruth {
    frame: String,
    /// camera_from_board: rotation vector (rad) and translation (m).
    rotation_vector_rad: [f64; 3],
    translation_m: [f64; 3],
    corners_px: Vec<[f64; 2]>,
}

impl RenderArgs {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = self.camera.apply(ctx.scenario()?)?;
        let camera = scenario.camera_model()?;
        let board = self.board.board()?;
        heliotwist::validate::check_positive("--distance-m", self.distance_m)?;
        heliotwist::validate::check_range("--max-tilt-deg", self.max_tilt_deg, 20.0, 75.0, "deg")?;
        heliotwist::validate::check_non_negative("--white-dn", self.white_dn)?;
        heliotwist::validate::check_non_negative("--black-dn", self.black_dn)?;
        let scene = scenario.scene(camera.max_dn(), !self.no_noise);
        let light = TargetLight {
            white_dn: self.white_dn,
            black_dn: self.black_dn,
            psf_sigma_px: scene.psf_sigma_px,
            sensor: scene.sensor,
            noise: !self.no_noise,
        };
        std::fs::create_dir_all(&self.out_dir)
            .with_context(|| format!("creating {}", self.out_dir.display()))?;
        let poses = calibration_views(
            &camera,
            &board,
            self.distance_m,
            self.views as usize,
            self.max_tilt_deg,
        );
        let mut views = Vec::new();
        let bar = heliotwist::experiment::progress_bar(true, poses.len() as u64, "views");
        for (k, pose) in poses.iter().enumerate() {
            let frame = render_checkerboard(&camera, &board, pose, &light, self.seed + k as u64);
            let name = format!("view-{k:02}.png");
            write_encoded_image(&frame, &self.out_dir.join(&name), &Encoded::Png)
                .map_err(|e| UsageError(e.to_string()))?;
            let Some(corners) = board.corner_pixels(&camera, pose) else {
                return Err(UsageError(format!(
                    "--distance-m {}: view {k} puts the board behind the camera",
                    self.distance_m
                ))
                .into());
            };
            let r = pose.rotation.scaled_axis();
            let t = pose.translation.vector;
            views.push(ViewTruth {
                frame: name,
                rotation_vector_rad: [r.x, r.y, r.z],
                translation_m: [t.x, t.y, t.z],
                corners_px: corners.iter().map(|p| [p.x, p.y]).collect(),
            });
            bar.inc(1);
        }
        bar.finish_and_clear();
        let truth = TargetTruth {
            camera,
            board,
            light,
            views,
        };
        let path = self.out_dir.join("truth.json");
        std::fs::write(&path, serde_json::to_string_pretty(&truth)?)
            .with_context(|| format!("writing {}", path.display()))?;
        println!(
            "wrote {} views of a {}x{} board ({} mm squares) at {} m and truth.json to {}",
            truth.views.len(),
            board.inner_cols,
            board.inner_rows,
            self.board.square_mm,
            self.distance_m,
            self.out_dir.display()
        );
        Ok(())
    }
}

/// `calibrate-lens`'s flags.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Frames of the chessboard (PNG, RAW10, RAW16 or JPEG; the size from the camera file).
    #[arg(required = true, value_name = "FRAME")]
    frames: Vec<PathBuf>,
    #[command(flatten)]
    board: BoardFlags,
    #[command(flatten)]
    camera: CameraFlag,
    /// Also fit k3 (by default fixed at 0: at a 35 mm lens's 10 deg field r^6 is below the
    /// corners' noise).
    #[arg(long)]
    fit_k3: bool,
    /// Write the calibrated camera: heliotwist TOML, or OpenCV FileStorage by extension (.yaml,
    /// .yml, .xml, .json). `--camera` and `[camera] model` accept either.
    #[arg(long, value_name = "CAMERA.toml")]
    out: Option<PathBuf>,
    #[command(flatten)]
    json: JsonFlag,
}

impl CalibrateArgs {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = self.camera.apply(ctx.scenario()?)?;
        let nominal = scenario.camera_model()?;
        let board = self.board.board()?;
        let mut frames = Vec::new();
        for path in &self.frames {
            let frame =
                read_camera_frame(path, nominal.width_px, nominal.height_px, nominal.max_dn())?;
            frames.push((path.display().to_string(), frame));
        }
        let cal = calibrate_lens(&frames, &board, &nominal, self.fit_k3)
            .map_err(|e| super::Failure::of(e.kind(), e))?;
        if let Some(out) = &self.out {
            let header = format!(
                "Written by `heliotwist calibrate-lens` from {} view(s) of a {}x{} board of {} mm\n\
                 squares: RMS reprojection error {:.4} px. Pitch and bit depth from {}.",
                cal.views.iter().filter(|v| v.found).count(),
                board.inner_cols,
                board.inner_rows,
                self.board.square_mm,
                cal.rms_px,
                nominal.name
            );
            save_camera(out, &cal.camera, Some(cal.rms_px), &header)
                .map_err(|e| super::Failure::of(e.kind(), e))?;
        }
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(&cal)?);
        } else {
            print_table(&cal);
            if let Some(out) = &self.out {
                println!(
                    "wrote {} (use it with --camera or [camera] model)",
                    out.display()
                );
            }
        }
        Ok(())
    }
}

fn print_table(cal: &LensCalibration) {
    let c = &cal.camera;
    let sd = cal.sigma;
    println!(
        "lens calibration: RMS reprojection error {:.4} px over {} view(s)",
        cal.rms_px,
        cal.views.iter().filter(|v| v.found).count()
    );
    println!(
        "  focal length  {:.3} +/- {:.3} px ({:.4} mm)",
        c.fx, sd.focal_length_px, c.focal_length_mm
    );
    println!(
        "  principal pt  ({:.3}, {:.3}) +/- ({:.3}, {:.3}) px",
        c.cx, c.cy, sd.cx_px, sd.cy_px
    );
    let d = c.distortion;
    println!(
        "  distortion    k1 {:.5} +/- {:.5}, k2 {:.4} +/- {:.4}, p1 {:.6}, p2 {:.6}, k3 {:.4}",
        d.k1, sd.k1, d.k2, sd.k2, d.p1, d.p2, d.k3
    );
    for v in &cal.views {
        match v.rms_px {
            Some(r) => println!("  {}: {r:.4} px", v.frame),
            None => println!("  {}: board not found (skipped)", v.frame),
        }
    }
}
