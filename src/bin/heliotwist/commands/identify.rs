//! `heliotwist identify`: a free decay's modes from time series (CSV, or made from the scenario's
//! blade), with their uncertainty, a stabilisation diagram and a Monte Carlo of their coverage.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use heliotwist::cv::video::GreyVideoWriter;
use heliotwist::render::encoding::to_8bit;

use heliotwist::experiment::identify::{
    frames_record, identify, monte_carlo, true_modes, Coverage, DecayOptions, FrameOutput,
    FreeDecay, IdentifyOptions, IdentifyReport,
};
use heliotwist::experiment::progress_bar;
use heliotwist::identify::series::Record;

use super::{Context, JsonFlag, UsageError};

/// `identify`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Records to identify together (CSV: `t_s`, one column per channel, optional `<channel>_sigma`
    /// columns; an empty cell is a lost sample). Without it the records are made from the
    /// scenario's blade (its free decay from a twist in its first two clamped modes).
    #[arg(long, value_name = "FILE.csv", num_args = 1..)]
    series: Vec<PathBuf>,
    /// Spans read (m), comma-separated, each at its nearest rung; default the quarter points (the
    /// lab blade's battens, where the thesis's vibrometer read).
    #[arg(long, value_name = "M,M,...", value_delimiter = ',', num_args = 1..)]
    spans_m: Option<Vec<f64>>,
    /// Sample rate of the made records (Hz): the camera's frame rate.
    #[arg(long, value_name = "HZ", default_value_t = 10.0)]
    rate_hz: f64,
    /// Length of the made records (s); 1020 s is the thesis's 17 minutes.
    #[arg(long, value_name = "S", default_value_t = 1020.0)]
    duration: f64,
    /// Each made sample's 1-sigma noise (deg).
    #[arg(long, value_name = "DEG", default_value_t = 0.01)]
    noise_deg: f64,
    /// Share of the made samples lost (0 to 0.9).
    #[arg(long, value_name = "P", default_value_t = 0.0)]
    loss: f64,
    /// The release: modes 1 and 2's peak twists (deg), comma-separated.
    #[arg(long, value_name = "DEG,DEG", value_delimiter = ',', num_args = 2, default_values_t = [2.0, 0.5])]
    initial_deg: Vec<f64>,
    /// Make the records from frames: each sample rendered as the scenario's camera sees the blade
    /// (`[camera]`, `[render]`, its sensor noise) and measured at every span by the loop's image
    /// pipeline, its own sigma kept (--noise-deg is then not used; --loss is the share of frames
    /// lost). No frame is written.
    #[arg(long)]
    frames: bool,
    /// With --frames: also write every frame (rendered whole, slower) to DIR as 16-bit PNGs with
    /// timestamps.csv and truth.csv (the true twist at each span), for `measure-sequence`; the
    /// first record only.
    #[arg(long, value_name = "DIR", requires = "frames")]
    write_frames: Option<PathBuf>,
    /// With --frames: also write every frame (rendered whole, 8-bit) to a video file (the first
    /// record only), at --rate-hz, with the codec of --video-codec.
    #[arg(long, value_name = "FILE.mp4", requires = "frames")]
    video: Option<PathBuf>,
    /// The video's four-character codec: avc1 (H.264, FFmpeg's libx264), MJPG, ...
    #[arg(long, value_name = "FOURCC", default_value = "avc1")]
    video_codec: String,
    /// Made records fitted together (their noise drawn from --seed, --seed + 1, ...).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1000))]
    records: u64,
    /// Seed of the first made record's noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Instead: N made records each identified alone, and how often the 95 % intervals of the
    /// first two modes hold the truth.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(2..=10000))]
    monte_carlo: Option<u64>,
    /// Highest ERA order of the stabilisation diagram.
    #[arg(long, value_name = "N", default_value_t = 24, value_parser = clap::value_parser!(u64).range(4..=200))]
    max_order: u64,
    /// Hankel block rows.
    #[arg(long, value_name = "N", default_value_t = 40, value_parser = clap::value_parser!(u64).range(2..=2000))]
    block_rows: u64,
    /// At most this many modes fitted (the strongest stable ones).
    #[arg(long, value_name = "N", default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..=40))]
    max_modes: u64,
    /// Write the made records as CSV files in DIR (record_000.csv, ...).
    #[arg(long, value_name = "DIR")]
    write_series: Option<PathBuf>,
    /// Draw the stabilisation diagram as STEM.png and STEM.svg.
    #[arg(long, value_name = "STEM")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    json: JsonFlag,
}

impl Args {
    fn decay(&self, scenario: &heliotwist::scenario::Scenario) -> super::CmdResult<DecayOptions> {
        let b = &scenario.blade;
        let spans_m = match &self.spans_m {
            Some(s) => s.clone(),
            None => (1..=4).map(|q| q as f64 * b.span_m / 4.0).collect(),
        };
        for x in &spans_m {
            if !(*x > 0.0 && *x <= b.span_m) {
                return Err(UsageError(format!(
                    "--spans-m {x}: a span in (0, {}] m (blade.span_m)",
                    b.span_m
                ))
                .into());
            }
        }
        let checks = [
            (
                "--rate-hz",
                self.rate_hz,
                self.rate_hz > 0.0 && self.rate_hz.is_finite(),
            ),
            (
                "--duration",
                self.duration,
                self.duration > 0.0 && self.duration.is_finite(),
            ),
            (
                "--noise-deg",
                self.noise_deg,
                self.noise_deg > 0.0 && self.noise_deg.is_finite(),
            ),
            ("--loss", self.loss, (0.0..=0.9).contains(&self.loss)),
        ];
        for (flag, v, ok) in checks {
            if !ok {
                return Err(UsageError(format!("{flag} {v}: out of range (see --help)")).into());
            }
        }
        Ok(DecayOptions {
            spans_m,
            rate_hz: self.rate_hz,
            duration_s: self.duration,
            noise_deg: self.noise_deg,
            loss: self.loss,
            initial_deg: [self.initial_deg[0], self.initial_deg[1]],
            seed: self.seed,
        })
    }

    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let opts = IdentifyOptions {
            max_order: self.max_order as usize,
            block_rows: self.block_rows as usize,
            max_modes: self.max_modes as usize,
            ..IdentifyOptions::default()
        };
        if !self.series.is_empty() {
            let records = self
                .series
                .iter()
                .map(|p| Record::read_csv(p))
                .collect::<Result<Vec<_>, _>>()?;
            let report = identify(&records, &opts, None)?;
            return self.print(&report);
        }
        let scenario = ctx.any_scenario()?;
        let decay = self.decay(&scenario)?;
        let truth = true_modes(&scenario);
        let made = FreeDecay::new(&scenario, &decay);
        let samples = made.t_s.len() as u64;
        if let Some(dir) = &self.write_frames {
            std::fs::create_dir_all(dir)?;
        }
        let video = match &self.video {
            Some(p) => Some(Arc::new(Mutex::new(GreyVideoWriter::new(
                p,
                &self.video_codec,
                self.rate_hz,
            )?))),
            None => None,
        };
        let max_dn = scenario.camera_model()?.max_dn();
        let from_frames = |i: u64, tick: &dyn Fn()| {
            let first = i == 0;
            let sink = video.as_ref().filter(|_| first).map(|v| {
                let v = Arc::clone(v);
                Box::new(move |_t: f64, frame: &heliotwist::render::Frame| {
                    let grey = to_8bit(frame, max_dn);
                    let mut w = v.lock().unwrap_or_else(|e| e.into_inner());
                    w.write(&grey).map_err(|e| e.to_string())
                })
                    as Box<dyn FnMut(f64, &heliotwist::render::Frame) -> Result<(), String> + Send>
            });
            let output = FrameOutput {
                dir: self.write_frames.as_deref().filter(|_| first),
                sink,
            };
            frames_record(
                &scenario,
                &decay,
                self.seed.wrapping_add(i << 32),
                output,
                tick,
            )
        };
        if let Some(n) = self.monte_carlo {
            let (len, unit) = if self.frames {
                (n * samples, "frames")
            } else {
                (n, "records")
            };
            let bar = progress_bar(!self.json.json, len, unit);
            let make = |i: u64| {
                if self.frames {
                    from_frames(i, &|| bar.inc(1)).ok()
                } else {
                    bar.inc(1);
                    Some(made.record(i))
                }
            };
            let cov = monte_carlo(&make, &opts, &truth, 2, n as usize);
            bar.finish_and_clear();
            return print_coverage(&cov, &truth, self.json.json);
        }
        let records: Vec<Record> = if self.frames {
            let bar = progress_bar(!self.json.json, self.records * samples, "frames");
            let records = (0..self.records)
                .map(|i| from_frames(i, &|| bar.inc(1)))
                .collect::<Result<Vec<_>, _>>()?;
            bar.finish_and_clear();
            if let Some(v) = video.and_then(|v| Arc::try_unwrap(v).ok()) {
                let n = v.into_inner().unwrap_or_else(|e| e.into_inner()).finish()?;
                if !self.json.json {
                    eprintln!(
                        "wrote {n} frames to {}",
                        self.video
                            .as_deref()
                            .map_or_else(String::new, |p| p.display().to_string())
                    );
                }
            }
            records
        } else {
            (0..self.records).map(|i| made.record(i)).collect()
        };
        if let Some(dir) = &self.write_series {
            std::fs::create_dir_all(dir)?;
            for (i, r) in records.iter().enumerate() {
                r.write_csv(&dir.join(format!("record_{i:03}.csv")))?;
            }
        }
        let report = identify(&records, &opts, Some(&truth))?;
        self.print(&report)
    }

    fn print(&self, report: &IdentifyReport) -> super::CmdResult {
        if let Some(stem) = &self.plot {
            let poles: Vec<(f64, usize, bool)> = report
                .diagram
                .iter()
                .map(|p| (p.freq_hz, p.order, p.stable))
                .collect();
            heliotwist::viz::plot::stabilisation_plot(&poles, stem)?;
        }
        if self.json.json {
            println!("{}", serde_json::to_string_pretty(report)?);
            return Ok(());
        }
        println!(
            "{} record(s), channels {}; {} samples fitted, chi^2/dof {:.3}, {} iterations",
            report.records,
            report.channels.join(", "),
            report.fit.samples,
            report.fit.chi2_per_dof,
            report.fit.iterations
        );
        println!("\nmode |   frequency (Hz) +- 95 %     |  damping (%) +- 95 %    | truth (Hz, %)          | error (sigmas: f, zeta)");
        for (k, m) in report.modes.iter().enumerate() {
            let f = &m.fitted;
            let truth = m
                .truth
                .map(|t| format!("{:>10.6} {:>9.5}", t.freq_hz, 100.0 * t.damping_ratio))
                .unwrap_or_else(|| format!("{:20}", "(not known)"));
            let err = match (m.freq_error_sigmas, m.damping_error_sigmas) {
                (Some(a), Some(b)) => format!("{a:.2}, {b:.2}"),
                _ => String::new(),
            };
            println!(
                "{:>4} | {:>11.6} +- {:<11.3e} | {:>9.5} +- {:<9.2e} | {truth} | {err}",
                k + 1,
                f.freq_hz,
                1.96 * f.freq_sigma_hz,
                100.0 * f.damping_ratio,
                196.0 * f.damping_sigma,
            );
        }
        if let Some(stem) = &self.plot {
            println!("\nStabilisation diagram: {}.png / .svg", stem.display());
        }
        Ok(())
    }
}

fn print_coverage(
    cov: &Coverage,
    truth: &[heliotwist::experiment::identify::TrueMode],
    json: bool,
) -> super::CmdResult {
    if json {
        println!("{}", serde_json::to_string_pretty(cov)?);
        return Ok(());
    }
    println!(
        "Monte Carlo: {} records, each identified alone",
        cov.records
    );
    println!("mode | truth (Hz, %)         | found | 95 % holds f / zeta | max |error| f / zeta  | sigma / spread f / zeta");
    for (k, tm) in truth.iter().enumerate().take(cov.found.len()) {
        println!(
            "{:>4} | {:>10.6} {:>9.5} | {:>5} | {:>8.0} % / {:>3.0} % | {:>8.2e} / {:>8.2e} | {:.2} / {:.2}",
            k + 1,
            tm.freq_hz,
            100.0 * tm.damping_ratio,
            cov.found[k],
            100.0 * cov.freq_coverage[k],
            100.0 * cov.damping_coverage[k],
            cov.max_freq_error[k],
            cov.max_damping_error[k],
            cov.sigma_ratio[k].0,
            cov.sigma_ratio[k].1,
        );
    }
    Ok(())
}
