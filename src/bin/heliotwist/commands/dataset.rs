//! `heliotwist dataset`: many frames with their truth files and a manifest, on all cores.

use std::path::PathBuf;

use heliotwist::experiment::dataset::generate;
use heliotwist::experiment::progress_bar;

use super::Context;

/// `dataset`'s flags.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Number of frames (at least 1).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    count: u64,
    /// Output directory (must not exist or be empty).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Base seed (frame k uses seed + k).
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

impl Args {
    /// Run the command.
    pub fn run(self, ctx: &Context) -> super::CmdResult {
        let scenario = ctx.scenario()?;
        let bar = progress_bar(true, self.count, "frames");
        let result = generate(
            &scenario,
            self.count as usize,
            &self.out,
            self.seed,
            &|done| bar.set_position(done as u64),
        );
        bar.finish_and_clear();
        match result {
            Ok(m) => {
                println!(
                    "wrote {} frames, their truth files and manifest.json to {}",
                    m.frames.len(),
                    self.out.display()
                );
                Ok(())
            }
            Err(e) => Err(e.into()),
        }
    }
}
