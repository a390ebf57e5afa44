//! `peristalsis report`: the numerics report.

use std::path::PathBuf;

/// `peristalsis report` arguments.
#[derive(clap::Args, Clone, Debug)]
pub struct ReportArgs {
    /// Directory to write the report into (created if missing).
    #[arg(long, default_value = "report", value_name = "DIR")]
    pub out: PathBuf,
    /// Small sweeps (seconds; for tests and CI) instead of the full ones (minutes).
    #[arg(long)]
    pub quick: bool,
}

/// Runs `peristalsis report` and prints where it is.
pub fn cli(args: &ReportArgs) -> anyhow::Result<()> {
    let clock = std::time::Instant::now();
    let written =
        hil::report::run(&hil::report::Options { out: args.out.clone(), quick: args.quick, progress: true })?;
    println!("report            {}", written.markdown.display());
    println!("plots and data    {} files in {}", written.files.len() - 1, args.out.display());
    println!("took              {:.1} s", clock.elapsed().as_secs_f64());
    Ok(())
}
