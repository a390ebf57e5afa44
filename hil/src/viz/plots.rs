//! Learning curves as CSV and SVG (like the paper's Fig. 8).

use crate::output::OutputError;
use plotters::prelude::*;
use std::path::Path;

/// Episodes per point of a plotted curve, so a curve has at most ~`points` points.
pub fn bin_size(episodes: usize, points: usize) -> usize {
    episodes.div_ceil(points.max(1)).max(1)
}

/// Means of consecutive bins of `bin` values.
pub fn binned(curve: &[f64], bin: usize) -> Vec<f64> {
    curve.chunks(bin.max(1)).map(|c| c.iter().sum::<f64>() / c.len() as f64).collect()
}

/// A row of `learning_curve.csv`.
#[derive(serde::Serialize)]
pub struct CurveRow {
    /// Episode, from 1.
    pub episode: usize,
    /// Mean reward of the episode's steps.
    pub mean_reward: f64,
}

/// `episode,mean_reward` per episode.
pub fn curve_rows(curve: &[f64]) -> impl Iterator<Item = CurveRow> + '_ {
    curve.iter().enumerate().map(|(i, &mean_reward)| CurveRow { episode: i + 1, mean_reward })
}

/// A band across seeds: per bin, the median and the min/max and quartiles.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Band {
    /// Episodes per bin.
    pub bin: usize,
    /// Median across seeds of the bin means.
    pub median: Vec<f64>,
    /// Smallest across seeds.
    pub min: Vec<f64>,
    /// Largest across seeds.
    pub max: Vec<f64>,
    /// First quartile.
    pub q1: Vec<f64>,
    /// Third quartile.
    pub q3: Vec<f64>,
}

impl Band {
    /// The band of `curves` (one per seed, equal lengths), in bins of `bin` episodes.
    pub fn of(curves: &[&[f64]], bin: usize) -> Band {
        let binned: Vec<Vec<f64>> = curves.iter().map(|c| binned(c, bin)).collect();
        let n = binned.iter().map(Vec::len).min().unwrap_or(0);
        let mut band = Band { bin, median: vec![], min: vec![], max: vec![], q1: vec![], q3: vec![] };
        for i in 0..n {
            let mut col: Vec<f64> = binned.iter().filter_map(|c| c.get(i).copied()).collect();
            col.sort_by(f64::total_cmp);
            let q = |p| crate::learn::study::quantile(&col, p);
            band.median.push(q(0.5));
            band.min.push(q(0.0));
            band.max.push(q(1.0));
            band.q1.push(q(0.25));
            band.q3.push(q(0.75));
        }
        band
    }

    /// `episode,median,min,q1,q3,max` per bin (episode = the bin's last).
    pub fn rows(&self) -> impl Iterator<Item = BandRow> + '_ {
        (0..self.median.len()).map(|i| {
            let g = |v: &Vec<f64>| v.get(i).copied().unwrap_or(f64::NAN);
            BandRow {
                episode: (i + 1) * self.bin,
                median: g(&self.median),
                min: g(&self.min),
                q1: g(&self.q1),
                q3: g(&self.q3),
                max: g(&self.max),
            }
        })
    }
}

/// A row of `learning_curve_seeds.csv`: one bin's exploring reward across seeds.
#[derive(serde::Serialize)]
pub struct BandRow {
    /// The bin's last episode.
    pub episode: usize,
    /// Median across seeds of the bin means.
    pub median: f64,
    /// Smallest across seeds.
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest across seeds.
    pub max: f64,
}

/// Greedy evaluations on the validation set over training, across seeds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct GreedyCurves {
    /// Episodes done at each checkpoint.
    pub episodes: Vec<f64>,
    /// Mean greedy dz per seed (outer) and checkpoint (inner).
    pub seeds: Vec<Vec<f64>>,
    /// Median over seeds per checkpoint.
    pub median: Vec<f64>,
    /// Smallest over seeds.
    pub min: Vec<f64>,
    /// Largest over seeds.
    pub max: Vec<f64>,
    /// The human window's mean dz on the same episodes.
    pub human: f64,
    /// Episode at which each seed's shipped table was taken.
    pub shipped_episode: Vec<u32>,
}

impl GreedyCurves {
    /// The curves of `runs` (one configuration).
    pub fn of(runs: &[crate::learn::Run]) -> GreedyCurves {
        let episodes: Vec<f64> = runs
            .first()
            .map(|r| r.checkpoints.iter().map(|c| f64::from(c.episode)).collect())
            .unwrap_or_default();
        let seeds: Vec<Vec<f64>> =
            runs.iter().map(|r| r.checkpoints.iter().map(|c| c.mean_dz).collect()).collect();
        let human = runs.first().and_then(|r| r.checkpoints.first()).map_or(f64::NAN, |c| {
            if c.ratio != 0.0 {
                c.mean_dz / c.ratio
            } else {
                f64::NAN
            }
        });
        let (mut median, mut min, mut max) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..episodes.len() {
            let mut col: Vec<f64> = seeds.iter().filter_map(|c| c.get(i).copied()).collect();
            col.sort_by(f64::total_cmp);
            median.push(crate::learn::study::quantile(&col, 0.5));
            min.push(crate::learn::study::quantile(&col, 0.0));
            max.push(crate::learn::study::quantile(&col, 1.0));
        }
        GreedyCurves {
            episodes,
            seeds,
            median,
            min,
            max,
            human,
            shipped_episode: runs.iter().map(|r| r.kept_episode).collect(),
        }
    }

    /// Median over seeds of the shipped table's greedy mean dz on the
    /// validation set (the plotted curve at the marked triangles) over the
    /// human window's on the same episodes.
    pub fn shipped_ratio(&self) -> f64 {
        let mut ratios: Vec<f64> = self
            .seeds
            .iter()
            .zip(&self.shipped_episode)
            .filter_map(|(c, &e)| {
                let i = self.episodes.iter().position(|&x| x == f64::from(e))?;
                Some(c.get(i)? / self.human)
            })
            .filter(|r| r.is_finite())
            .collect();
        ratios.sort_by(f64::total_cmp);
        crate::learn::study::quantile(&ratios, 0.5)
    }

    /// `episode,median_mean_dz,min,max,human_mean_dz` per checkpoint.
    pub fn rows(&self) -> impl Iterator<Item = GreedyRow> + '_ {
        self.episodes.iter().enumerate().map(|(i, &episode)| {
            let g = |v: &Vec<f64>| v.get(i).copied().unwrap_or(f64::NAN);
            GreedyRow {
                // Episode counts (u32) held as f64 for plotting.
                episode: episode as u64,
                median_mean_dz: g(&self.median),
                min: g(&self.min),
                max: g(&self.max),
                human_mean_dz: self.human,
            }
        })
    }
}

/// A row of `greedy_curve_seeds.csv`: one validation checkpoint across seeds.
#[derive(serde::Serialize)]
pub struct GreedyRow {
    /// Episodes done.
    pub episode: u64,
    /// Median across seeds of the greedy mean dz.
    pub median_mean_dz: f64,
    /// Smallest across seeds.
    pub min: f64,
    /// Largest across seeds.
    pub max: f64,
    /// The human window's mean dz on the same episodes.
    pub human_mean_dz: f64,
}

/// The learning figure: greedy evaluation on the validation set against
/// episodes (median and band over seeds, the human window's line, the
/// shipped tables marked) above the exploring reward per episode.
pub fn draw_learning(
    path: &Path,
    title: &str,
    greedy: &GreedyCurves,
    bin: usize,
    line: &[f64],
    band: Option<&Band>,
) -> Result<(), OutputError> {
    let err = |e: &dyn std::fmt::Display| OutputError::plot(path, e);
    let root = SVGBackend::new(path, (720, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (top, bottom) = root.split_vertically(400);
    let title_area = top.titled(title, ("sans-serif", 15)).map_err(|e| err(&e))?;
    draw_greedy(&title_area, greedy).map_err(|e| err(&e))?;
    let caption = format!("exploring (training) episodes, {bin}-episode means");
    draw_reward(&bottom, &caption, bin, line, band, None).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Room above the data, as a share of its range, that the legend fills (upper
/// left), so the legend covers no part of a curve whatever its shape.
const LEGEND_HEADROOM: f64 = 0.55;
/// Pixels right of the plot, so the last x tick label is not cut.
const RIGHT_MARGIN: u32 = 30;

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;
type DrawResult = Result<(), DrawingAreaErrorKind<std::io::Error>>;

fn draw_greedy(area: &Area<'_>, g: &GreedyCurves) -> DrawResult {
    let all = g.min.iter().chain(&g.max).chain(std::iter::once(&g.human)).copied().filter(|x| x.is_finite());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let (lo, hi) = if lo.is_finite() { (lo.min(0.0), hi.max(lo + 1e-6)) } else { (0.0, 1.0) };
    let pad = 0.05 * (hi - lo);
    let last = g.episodes.last().copied().unwrap_or(1.0).max(1.0);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .margin_right(RIGHT_MARGIN)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..last * 1.02, (lo - pad)..(hi + LEGEND_HEADROOM * (hi - lo)))?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc("greedy mean dz, validation set")
        .y_label_formatter(&|y| format!("{y:.2}"))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .light_line_style(WHITE)
        .draw()?;
    if g.seeds.len() > 1 {
        let outer: Vec<(f64, f64)> = g
            .episodes
            .iter()
            .zip(&g.max)
            .map(|(&e, &y)| (e, y))
            .chain(g.episodes.iter().zip(&g.min).rev().map(|(&e, &y)| (e, y)))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(outer, BLUE.mix(0.15))))?
            .label("min-max over seeds")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], BLUE.mix(0.15).filled()));
    }
    chart
        .draw_series(LineSeries::new(
            g.episodes.iter().zip(&g.median).map(|(&e, &y)| (e, y)),
            BLUE.stroke_width(2),
        ))?
        .label(if g.seeds.len() > 1 { "median over seeds" } else { "greedy table" })
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(LineSeries::new([(0.0, g.human), (last * 1.02, g.human)], RED.stroke_width(1)))?
        .label("human window [1 1 0 0 0], same episodes")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED));
    // The shipped tables: each seed's value at the checkpoint it was taken.
    let marks: Vec<(f64, f64)> = g
        .seeds
        .iter()
        .zip(&g.shipped_episode)
        .filter_map(|(c, &e)| {
            let i = g.episodes.iter().position(|&x| x == f64::from(e))?;
            Some((f64::from(e), *c.get(i)?))
        })
        .collect();
    chart
        .draw_series(marks.iter().map(|&p| TriangleMarker::new(p, 7, BLACK.filled())))?
        .label("shipped table")
        .legend(|(x, y)| TriangleMarker::new((x + 8, y), 5, BLACK.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Draws mean reward per episode (binned) with an optional band and a
/// horizontal reference line (the human window's mean reward).
pub fn draw_curve(
    path: &Path,
    title: &str,
    bin: usize,
    line: &[f64],
    band: Option<&Band>,
    human: Option<f64>,
) -> Result<(), OutputError> {
    let err = |e: &dyn std::fmt::Display| OutputError::plot(path, e);
    let root = SVGBackend::new(path, (720, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    draw_reward(&root, title, bin, line, band, human).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

fn draw_reward(
    area: &Area<'_>,
    title: &str,
    bin: usize,
    line: &[f64],
    band: Option<&Band>,
    human: Option<f64>,
) -> DrawResult {
    let mut all: Vec<f64> = line.to_vec();
    if let Some(b) = band {
        all.extend(&b.min);
        all.extend(&b.max);
    }
    all.extend(human);
    let lo = all.iter().copied().filter(|x| x.is_finite()).fold(f64::INFINITY, f64::min).min(0.0);
    let hi = all.iter().copied().filter(|x| x.is_finite()).fold(f64::NEG_INFINITY, f64::max).max(1e-6);
    let pad = 0.05 * (hi - lo);
    let episodes = (line.len() * bin) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .margin_right(RIGHT_MARGIN)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..episodes.max(1.0), (lo - pad)..(hi + LEGEND_HEADROOM * (hi - lo)))?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc("mean reward per step (dz)")
        .y_label_formatter(&|y| format!("{y:.4}"))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .light_line_style(WHITE)
        .draw()?;
    let x = |i: usize| ((i + 1) * bin) as f64;
    if let Some(b) = band {
        let outer: Vec<(f64, f64)> = (0..b.max.len())
            .map(|i| (x(i), b.max[i]))
            .chain((0..b.min.len()).rev().map(|i| (x(i), b.min[i])))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(outer, BLUE.mix(0.12))))?
            .label("min-max over seeds")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], BLUE.mix(0.12).filled()));
        let inner: Vec<(f64, f64)> = (0..b.q3.len())
            .map(|i| (x(i), b.q3[i]))
            .chain((0..b.q1.len()).rev().map(|i| (x(i), b.q1[i])))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(inner, BLUE.mix(0.3))))?
            .label("quartiles")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], BLUE.mix(0.3).filled()));
    }
    chart
        .draw_series(LineSeries::new(line.iter().enumerate().map(|(i, &y)| (x(i), y)), BLUE.stroke_width(2)))?
        .label(if band.is_some() { "median over seeds" } else { "mean reward per episode" })
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLUE.stroke_width(2)));
    if let Some(h) = human {
        chart
            .draw_series(LineSeries::new([(0.0, h), (episodes, h)], RED.stroke_width(1)))?
            .label("human window [1 1 0 0 0], greedy")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}
