//! `peristalsis sweep` and `peristalsis sweep merge`.

use crate::learner_args::OverrideFlags;
use anyhow::{bail, Result};
use clap::{Args, Subcommand};
use hil::sil::progress::{bar, Style};
use hil::sweep::{LearnerSettings, Shard, Sweep};
use std::path::PathBuf;

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The grid file (TOML): base scene keys, a [grid] table of scene keys and their values,
    /// an optional [learner] table (as this command's learner flags, which win over it).
    #[arg(value_name = "GRID.toml", required = true)]
    pub grid: Option<PathBuf>,
    /// The sweep directory: the plan (sweep.json) and one results directory per cell under cells/.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    /// Seeds per grid point: this many, from --seed on.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000), conflicts_with = "seed_list")]
    pub seeds: u32,
    /// The first seed of --seeds.
    #[arg(long, default_value_t = 1, conflicts_with = "seed_list")]
    pub seed: u64,
    /// The seeds, listed (e.g. 3,17,40) instead of --seeds/--seed.
    #[arg(long, value_delimiter = ',', value_name = "S1,S2,..")]
    pub seed_list: Option<Vec<u64>>,
    /// Run only the cells with index % N == I (a Slurm array task: $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Threads, one cell on each (default: $SLURM_CPUS_PER_TASK in a Slurm task, else all cores).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Merge after the sweep (as `sweep merge DIR`; fails while cells are missing).
    #[arg(long)]
    pub merge: bool,
    /// Print this shard's cells (index and directory under cells/) and whether each is done; train nothing.
    #[arg(long)]
    pub list: bool,
    /// Run even above the work budget.
    #[arg(long)]
    pub force: bool,
    /// No progress bar and no line per cell.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub learner: LearnerFlags,
}

/// The learner settings on the command line (each wins over the grid file's [learner]).
#[derive(Args)]
pub struct LearnerFlags {
    /// Named learner configuration (default: the default configuration).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(hil::learn::config_names()))]
    pub config: Option<String>,
    #[command(flatten)]
    pub overrides: OverrideFlags,
    /// Test episodes per cell (default 64).
    #[arg(long)]
    pub test_episodes: Option<u32>,
    /// Validation episodes per cell (default 16).
    #[arg(long)]
    pub validation_episodes: Option<u32>,
    /// Train from each scene's own start only.
    #[arg(long)]
    pub fixed_start: bool,
}

#[derive(Subcommand)]
pub enum SweepCommand {
    /// Merge a sweep directory's cells into sweep.csv (one row per cell and seed) and sweep.svg.
    Merge {
        /// The sweep directory (--out of the sweep).
        dir: PathBuf,
    },
}

impl LearnerFlags {
    fn settings(&self) -> LearnerSettings {
        LearnerSettings {
            config: self.config.clone(),
            overrides: self.overrides.0.clone(),
            test_episodes: self.test_episodes,
            validation_episodes: self.validation_episodes,
            fixed_start: self.fixed_start.then_some(true),
        }
    }
}

fn merge(dir: &std::path::Path) -> Result<()> {
    let merged = hil::sweep::merge(dir)?;
    println!("merged {} rows into {} and {}", merged.rows.len(), merged.csv.display(), merged.svg.display());
    Ok(())
}

pub fn sweep(args: SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge { dir }) = &args.command {
        return merge(dir);
    }
    let (Some(grid), Some(out)) = (&args.grid, &args.out) else {
        bail!("sweep needs GRID.toml and --out DIR")
    };
    let seeds = match &args.seed_list {
        Some(list) => list.clone(),
        None => (0..u64::from(args.seeds)).map(|i| args.seed.saturating_add(i)).collect(),
    };
    let sweep = Sweep::from_file(grid, args.learner.settings(), seeds)?;
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?.unwrap_or(Shard::ALL);
    let cells: Vec<_> = sweep.cells().filter(|c| shard.takes(c.index)).collect();
    if args.list {
        hil::sweep::check_plan(&sweep, out)?;
        for c in &cells {
            let name = sweep.cell_name(c);
            let done = out.join(hil::sweep::CELLS_DIR).join(&name).join(hil::sweep::CELL_FILE).exists();
            println!("{:>6} {name}{}", c.index, if done { "  (done)" } else { "" });
        }
        println!("{} of {} cells in shard {}/{}", cells.len(), sweep.len(), shard.index, shard.count);
        return Ok(());
    }
    let work: f64 = cells
        .iter()
        .map(|c| hil::sil::budget::work(c.point.family.base(), f64::from(sweep.config.episodes)))
        .sum();
    if work > hil::sil::budget::BUDGET && !args.force {
        bail!(
            "sweep: {work:.3e} particle substeps in this shard ({} cells x {} episodes, about {:.1} core-hours) \
             is above the budget of {:.0e}; pass --force, or split it with --shard I/N",
            cells.len(),
            sweep.config.episodes,
            work * hil::sil::budget::SECONDS_PER_PARTICLE_SUBSTEP / 3600.0,
            hil::sil::budget::BUDGET
        );
    }
    let slurm_cpus = std::env::var("SLURM_CPUS_PER_TASK").ok().and_then(|v| v.parse::<usize>().ok());
    let threads = args
        .threads
        .map(|t| t as usize)
        .or(slurm_cpus.filter(|&n| n > 0))
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let episodes = u64::from(sweep.config.episodes);
    let progress = bar(episodes * cells.len() as u64, Style::Episodes, !args.quiet);
    progress.set_message(format!("sweep shard {}/{}: {} cells", shard.index, shard.count, cells.len()));
    let outcome = hil::sweep::run(&sweep, out, shard, threads, &|event| match event {
        hil::sweep::Event::Episode => progress.inc(1),
        hil::sweep::Event::Cell { name, what } => {
            if what != "trained" {
                progress.inc(episodes);
            }
            if !args.quiet {
                progress.suspend(|| eprintln!("cell {name}: {what}"));
            }
        }
    })?;
    progress.finish_and_clear();
    println!(
        "sweep {}: shard {}/{} ran {} of {} cells on {} threads: {} trained, {} already done, {} busy",
        out.display(),
        shard.index,
        shard.count,
        cells.len(),
        sweep.len(),
        threads.min(cells.len().max(1)),
        outcome.trained.len(),
        outcome.skipped.len(),
        outcome.busy.len()
    );
    if !outcome.busy.is_empty() {
        bail!(
            "{} cell(s) are held by another live run (first: {}); run the sweep again once it ends",
            outcome.busy.len(),
            outcome.busy[0]
        );
    }
    if args.merge {
        merge(out)?;
    }
    Ok(())
}
