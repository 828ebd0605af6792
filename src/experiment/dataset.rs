//! `heliotwist dataset`: many frames over a documented range of states and noise levels, with their
//! truth files and a manifest, rendered on all cores.
//!
//! Frame k (seeded by `seed + k`) draws: the profile in turn (collective, cyclic, uniform); a twist
//! amplitude uniform in [-45, 45] deg; the solar pressure uniform in [0, 9.08e-6] Pa (flat to the
//! physical 1 AU coning); the read noise uniform in [1, 4] DN and the exposure uniform in [5, 15] ms
//! (membrane 290 to 870 DN). Everything else is the scenario's.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use crate::camera::MountedCamera;
use crate::geometry::{BladeGeometry, DeformedBlade, TwistProfile, PHYSICAL_SOLAR_PRESSURE_1AU_PA};
use crate::render::noise::Rng;
use crate::render::truth::{write_frame, FrameTruth, WriteError};
use crate::render::{render_frame, Frame, Scene};
use crate::scenario::{Scenario, ScenarioError};

/// One frame's entry in `manifest.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ManifestEntry {
    /// Image file.
    pub image: String,
    /// Truth file.
    pub truth: String,
    /// Profile.
    pub profile: String,
    /// Twist amplitude (deg).
    pub amplitude_deg: f64,
    /// True differential twist at the station (deg).
    pub true_differential_twist_deg: f64,
    /// Solar pressure (Pa).
    pub solar_pressure_pa: f64,
    /// Read noise (DN).
    pub read_noise_dn: f64,
    /// Exposure (ms).
    pub exposure_ms: f64,
    /// Seed.
    pub seed: u64,
}

/// The manifest.
#[derive(Debug, Clone, Serialize)]
pub struct Manifest {
    /// Format tag.
    pub format: String,
    /// Base seed.
    pub seed: u64,
    /// The frames.
    pub frames: Vec<ManifestEntry>,
}

/// Why a dataset could not be written.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// The output directory exists and is not empty.
    #[error(
        "{0} exists and is not empty: choose a new directory (datasets are never overwritten)"
    )]
    Exists(PathBuf),
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The scenario's camera could not be loaded.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

impl DatasetError {
    /// An output folder that is not empty, or a scenario that cannot be used, is the user's; a
    /// file that cannot be written the run's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        match self {
            Self::Exists(_) | Self::Scenario(_) => crate::validate::ErrorKind::UserInput,
            Self::Write(_) => crate::validate::ErrorKind::Run,
        }
    }
}

/// What every frame of a dataset shares: the camera (read once), the scene, the blade and station.
#[derive(Debug, Clone)]
pub struct DatasetBase {
    /// The camera on its mount.
    pub camera: MountedCamera,
    /// The scene (exposure and read noise are drawn per frame).
    pub scene: Scene,
    /// The blade's geometry (the solar pressure is drawn per frame).
    pub geometry: BladeGeometry,
    /// The station (m).
    pub station_m: f64,
}

impl DatasetBase {
    /// The scenario's camera, scene, blade and station.
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        let camera = scenario.mounted_camera()?;
        Ok(Self {
            scene: scenario.scene(camera.model.max_dn(), true),
            camera,
            geometry: scenario.blade_geometry(),
            station_m: scenario.station_m(),
        })
    }
}

/// One frame of a dataset.
#[derive(Debug, Clone)]
pub struct DatasetFrame {
    /// The frame.
    pub frame: Frame,
    /// Its ground truth.
    pub truth: FrameTruth,
    /// Its line in the manifest.
    pub entry: ManifestEntry,
}

/// Draw frame k's parameters and render it.
pub fn dataset_frame(base: &DatasetBase, seed: u64) -> DatasetFrame {
    let mut rng = Rng::new(seed ^ 0xD1B5_4A32_D192_ED03);
    let profile = match seed % 3 {
        0 => TwistProfile::Collective,
        1 => TwistProfile::Cyclic,
        _ => TwistProfile::Uniform,
    };
    let amplitude_deg = -45.0 + 90.0 * rng.uniform();
    let solar_pressure_pa = PHYSICAL_SOLAR_PRESSURE_1AU_PA * rng.uniform();
    let mut scene = base.scene;
    scene.sensor.read_noise_dn = 1.0 + 3.0 * rng.uniform();
    scene.exposure_ms = 5.0 + 10.0 * rng.uniform();
    let blade = DeformedBlade::from_profile(
        &base.geometry.with_solar_pressure(solar_pressure_pa),
        profile,
        amplitude_deg.to_radians(),
    );
    let station = base.station_m;
    let frame = render_frame(&base.camera, &blade, &scene, station, seed);
    let name = format!("frame-{seed:06}");
    let profile_name = format!("{profile:?}").to_lowercase();
    let truth = FrameTruth::new(
        &base.camera,
        &blade,
        &scene,
        station,
        seed,
        &format!("{name}.png"),
        &format!("profile:{profile_name}:{amplitude_deg}"),
    );
    let entry = ManifestEntry {
        image: format!("{name}.png"),
        truth: format!("{name}.json"),
        profile: profile_name,
        amplitude_deg,
        true_differential_twist_deg: truth.station.true_differential_twist_deg,
        solar_pressure_pa,
        read_noise_dn: scene.sensor.read_noise_dn,
        exposure_ms: scene.exposure_ms,
        seed,
    };
    DatasetFrame {
        frame,
        truth,
        entry,
    }
}

/// Generate `count` frames into `dir` (created; must not exist or be empty), on all cores.
/// `progress` receives the number of frames done.
pub fn generate(
    scenario: &Scenario,
    count: usize,
    dir: &Path,
    seed: u64,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Manifest, DatasetError> {
    if dir.exists()
        && std::fs::read_dir(dir)
            .map(|mut d| d.next().is_some())
            .unwrap_or(true)
    {
        return Err(DatasetError::Exists(dir.to_path_buf()));
    }
    let write_err = |path: &Path, e: &dyn std::fmt::Display| WriteError {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| write_err(dir, &e))?;
    let base = DatasetBase::new(scenario)?;
    let done = AtomicUsize::new(0);
    let entries: Vec<ManifestEntry> = (0..count as u64)
        .into_par_iter()
        .map(|k| {
            let DatasetFrame {
                frame,
                truth,
                entry,
            } = dataset_frame(&base, seed + k);
            write_frame(
                &frame,
                &truth,
                &dir.join(&entry.image),
                &dir.join(&entry.truth),
            )?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            Ok(entry)
        })
        .collect::<Result<_, DatasetError>>()?;
    let manifest = Manifest {
        format: "heliotwist-dataset/1".to_string(),
        seed,
        frames: entries,
    };
    let path = dir.join("manifest.json");
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| write_err(&path, &e))?;
    std::fs::write(&path, text).map_err(|e| write_err(&path, &e))?;
    Ok(manifest)
}

/// One committed sample frame of `synthetic-data/`.
#[derive(Debug, Clone)]
pub struct SampleCase {
    /// File stem.
    pub name: String,
    /// Profile.
    pub profile: TwistProfile,
    /// Amplitude (deg).
    pub amplitude_deg: f64,
    /// With noise.
    pub noise: bool,
    /// Seed.
    pub seed: u64,
}

/// The sample in `synthetic-data/`: two noiseless frames (flat; 20 deg collective) and one noisy
/// frame (-30 deg cyclic, seed 7), all on the default scenario.
pub fn sample_cases() -> Vec<SampleCase> {
    vec![
        SampleCase {
            name: "flat-noiseless".into(),
            profile: TwistProfile::Uniform,
            amplitude_deg: 0.0,
            noise: false,
            seed: 1,
        },
        SampleCase {
            name: "collective-20deg-noiseless".into(),
            profile: TwistProfile::Collective,
            amplitude_deg: 20.0,
            noise: false,
            seed: 1,
        },
        SampleCase {
            name: "cyclic-minus30deg-seed7".into(),
            profile: TwistProfile::Cyclic,
            amplitude_deg: -30.0,
            noise: true,
            seed: 7,
        },
    ]
}

/// Render one sample case on the default scenario.
pub fn render_sample(case: &SampleCase) -> Result<(Frame, FrameTruth), DatasetError> {
    let s = Scenario::default();
    let camera = s.mounted_camera()?;
    let scene = s.scene(camera.model.max_dn(), case.noise);
    let blade = s.deformed_blade(case.profile, case.amplitude_deg.to_radians());
    let station = s.station_m();
    let frame = render_frame(&camera, &blade, &scene, station, case.seed);
    let profile = format!("{:?}", case.profile).to_lowercase();
    let truth = FrameTruth::new(
        &camera,
        &blade,
        &scene,
        station,
        case.seed,
        &format!("{}.png", case.name),
        &format!("profile:{profile}:{}", case.amplitude_deg),
    );
    Ok((frame, truth))
}
