//! Learning curves as CSV and SVG (like the paper's Fig. 8).

use crate::output::OutputError;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Episodes per point of a plotted curve, so a curve has at most ~`points` points.
pub fn bin_size(episodes: usize, points: usize) -> usize {
    episodes.div_ceil(points.max(1)).max(1)
}

/// Means of consecutive bins of `bin` values.
pub fn binned(curve: &[f64], bin: usize) -> Vec<f64> {
    curve.chunks(bin.max(1)).map(|c| c.iter().sum::<f64>() / c.len() as f64).collect()
}

/// `episode,mean_reward` per episode.
pub fn curve_csv(curve: &[f64]) -> String {
    let mut out = String::from("episode,mean_reward\n");
    for (i, r) in curve.iter().enumerate() {
        let _ = writeln!(out, "{},{:.9e}", i + 1, r);
    }
    out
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
            let q = |p| crate::study::quantile(&col, p);
            band.median.push(q(0.5));
            band.min.push(q(0.0));
            band.max.push(q(1.0));
            band.q1.push(q(0.25));
            band.q3.push(q(0.75));
        }
        band
    }

    /// `episode,median,min,q1,q3,max` per bin (episode = the bin's last).
    pub fn csv(&self) -> String {
        let mut out = String::from("episode,median,min,q1,q3,max\n");
        for i in 0..self.median.len() {
            let g = |v: &Vec<f64>| v.get(i).copied().unwrap_or(f64::NAN);
            let _ = writeln!(
                out,
                "{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
                (i + 1) * self.bin,
                g(&self.median),
                g(&self.min),
                g(&self.q1),
                g(&self.q3),
                g(&self.max)
            );
        }
        out
    }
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
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..episodes.max(1.0), (lo - pad)..(hi + pad))
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc("mean reward per step (dz)")
        .y_label_formatter(&|y| format!("{y:.4}"))
        .x_label_formatter(&|x| format!("{x:.0}"))
        .light_line_style(WHITE)
        .draw()
        .map_err(|e| err(&e))?;
    let x = |i: usize| ((i + 1) * bin) as f64;
    if let Some(b) = band {
        let outer: Vec<(f64, f64)> = (0..b.max.len())
            .map(|i| (x(i), b.max[i]))
            .chain((0..b.min.len()).rev().map(|i| (x(i), b.min[i])))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(outer, BLUE.mix(0.12))))
            .map_err(|e| err(&e))?
            .label("min-max over seeds")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], BLUE.mix(0.12).filled()));
        let inner: Vec<(f64, f64)> = (0..b.q3.len())
            .map(|i| (x(i), b.q3[i]))
            .chain((0..b.q1.len()).rev().map(|i| (x(i), b.q1[i])))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(inner, BLUE.mix(0.3))))
            .map_err(|e| err(&e))?
            .label("quartiles")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], BLUE.mix(0.3).filled()));
    }
    chart
        .draw_series(LineSeries::new(line.iter().enumerate().map(|(i, &y)| (x(i), y)), BLUE.stroke_width(2)))
        .map_err(|e| err(&e))?
        .label(if band.is_some() { "median over seeds" } else { "mean reward per episode" })
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLUE.stroke_width(2)));
    if let Some(h) = human {
        chart
            .draw_series(LineSeries::new([(0.0, h), (episodes, h)], RED.stroke_width(1)))
            .map_err(|e| err(&e))?
            .label("human window [1 1 0 0 0], greedy")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
