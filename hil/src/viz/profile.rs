//! The performance profile of a seed study (Agarwal et al. 2021): the share of (seed, test
//! episode) pairs whose ratio to the human window is above each threshold, with its 95%
//! stratified-bootstrap band ([`crate::learn::stats::profile_band`]), as an SVG.

use crate::learn::stats::{profile_band, BOOTSTRAP_SEED};
use crate::output::OutputError;
use plotters::prelude::*;
use std::path::Path;

/// Thresholds a profile is drawn at.
pub const THRESHOLDS: usize = 201;
/// The curve's colour (pure blue, so a rendered picture can find it).
pub const CURVE: RGBColor = RGBColor(0, 0, 255);
/// The ceiling's vertical line (pure red).
pub const CEILING: RGBColor = RGBColor(255, 0, 0);

/// A performance profile: a share (with its band) at each threshold.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Profile {
    /// The thresholds, evenly spaced from the lowest score (or 0) to past the highest.
    pub thresholds: Vec<f64>,
    /// Share of pairs above each threshold.
    pub share: Vec<f64>,
    /// The band's lower edge.
    pub lo: Vec<f64>,
    /// The band's upper edge.
    pub hi: Vec<f64>,
    /// The state space's ceiling on the test set, drawn as a vertical line, if known.
    pub ceiling: Option<f64>,
}

impl Profile {
    /// The profile of `runs` (a seed's per-episode ratios each), its band from `resamples`
    /// seeded stratified resamples.
    pub fn of(runs: &[Vec<f64>], ceiling: Option<f64>, resamples: usize) -> Profile {
        let all = runs.iter().flatten().copied().chain(ceiling).filter(|x| x.is_finite());
        let (lo, hi) = all.fold((0.0f64, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
        let hi = if hi > lo { hi + 0.1 * (hi - lo) } else { lo + 1.0 };
        let thresholds: Vec<f64> =
            (0..THRESHOLDS).map(|i| lo + (hi - lo) * i as f64 / (THRESHOLDS - 1) as f64).collect();
        let band = profile_band(runs, &thresholds, resamples, BOOTSTRAP_SEED);
        Profile {
            share: band.iter().map(|b| b.0).collect(),
            lo: band.iter().map(|b| b.1).collect(),
            hi: band.iter().map(|b| b.2).collect(),
            thresholds,
            ceiling,
        }
    }

    /// The profile as an SVG (`path` names it in errors).
    pub fn svg(&self, path: &Path, title: &str) -> Result<String, OutputError> {
        let err = |e: &dyn std::fmt::Display| OutputError::plot(path, e);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (720, 420)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| err(&e))?;
            self.draw(&root, title).map_err(|e| err(&e))?;
            root.present().map_err(|e| err(&e))?;
        }
        Ok(svg)
    }

    fn draw(
        &self,
        root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
        title: &str,
    ) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
        let (x0, x1) =
            (self.thresholds.first().copied().unwrap_or(0.0), self.thresholds.last().copied().unwrap_or(1.0));
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 14))
            .margin(10)
            .margin_right(30)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, -0.02..1.05)?;
        chart
            .configure_mesh()
            .x_desc("threshold: test ratio to the human window (one episode)")
            .y_desc("share of (seed, test episode) pairs above")
            .light_line_style(WHITE)
            .draw()?;
        let points = |ys: &[f64]| self.thresholds.iter().copied().zip(ys.iter().copied()).collect::<Vec<_>>();
        let mut outer = points(&self.hi);
        outer.extend(points(&self.lo).into_iter().rev());
        chart
            .draw_series(std::iter::once(Polygon::new(outer, CURVE.mix(0.15))))?
            .label("95% stratified bootstrap (seeds, episodes)")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], CURVE.mix(0.15).filled()));
        chart
            .draw_series(LineSeries::new(points(&self.share), CURVE.stroke_width(2)))?
            .label("share of runs above")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], CURVE.stroke_width(2)));
        if let Some(c) = self.ceiling {
            chart
                .draw_series(LineSeries::new([(c, 0.0), (c, 1.0)], CEILING.stroke_width(2)))?
                .label("the state space's ceiling (mean test ratio)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], CEILING.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    }
}
