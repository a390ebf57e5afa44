//! The spatiotemporal map of an episode, as motility research reads
//! manometry: time across, ring down the side, colour the wall's load (the
//! ring's mean outward radial displacement, the bulge a bolus pushes and the
//! sensor reads), the contracting rings as a red band over it (contraction
//! told from passive load) and every bolus's path as a line.

use crate::motility::EpisodeRecord;
use crate::output::OutputError;
use plotters::prelude::*;
use std::path::Path;

/// The colour of the contraction band (not on the load scale, nor a bolus's).
pub const CONTRACTING: RGBColor = RGBColor(220, 20, 60);

/// One colour per bolus, in table order (repeating past the fifth).
pub const BOLUS_COLOURS: [RGBColor; 5] = [
    RGBColor(255, 140, 0),
    RGBColor(0, 170, 0),
    RGBColor(148, 0, 211),
    RGBColor(139, 69, 19),
    RGBColor(0, 0, 0),
];

/// The load scale's stops, light (least outward) to dark (most outward): ColorBrewer "Blues".
const SCALE: [(u8, u8, u8); 5] =
    [(247, 251, 255), (198, 219, 239), (107, 174, 214), (33, 113, 181), (8, 48, 107)];

/// Where the map's cells lie in the picture, in pixels (for readers of the picture, such as tests).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The picture's size.
    pub width: u32,
    pub height: u32,
    /// The cells' area: left, top, right, bottom.
    pub area: (i32, i32, i32, i32),
    /// The colour bar's: left, top, right, bottom (the cells' rows, so the scale reads against them).
    pub bar: (i32, i32, i32, i32),
}

/// The colour of a faulty ring's frame.
pub const FAULTY: RGBColor = RGBColor(0, 0, 0);

const WIDTH: u32 = 1200;
const TITLE: u32 = 50;
/// A title line's height (a faulty tube's map has a third, naming the faults).
const TITLE_LINE: u32 = 22;
const MARGIN: u32 = 10;
const Y_LABELS: u32 = 60;
const X_LABELS: u32 = 50;
/// The column right of the cells: the colour bar with its labels, then the legend.
const BAR: u32 = 330;
/// The colour bar's part of that column (its labels and the bar).
const SCALE_COLUMN: u32 = 120;
/// The colour bar's left margin.
const SCALE_LEFT: u32 = 4;

impl Frame {
    /// The layout of `record`'s map: rows of 20 px for a short tube, at least 2 px a ring.
    pub fn of(record: &EpisodeRecord) -> Frame {
        let rows = (20 * record.rings as u32).clamp(200, 800).max(2 * record.rings as u32);
        let title = title_height(record);
        let height = title + 2 * MARGIN + rows + X_LABELS;
        let left = (MARGIN + Y_LABELS) as i32;
        let (top, bottom) = ((title + MARGIN) as i32, (title + MARGIN + rows) as i32);
        let column = WIDTH - BAR;
        let bar =
            ((column + SCALE_LEFT + Y_LABELS) as i32, top, (column + SCALE_COLUMN - MARGIN) as i32, bottom);
        Frame { width: WIDTH, height, area: (left, top, (column - MARGIN) as i32, bottom), bar }
    }
}

/// The title's height: two lines, and a third naming a faulty tube's faults.
fn title_height(record: &EpisodeRecord) -> u32 {
    if record.faults.is_empty() {
        TITLE
    } else {
        TITLE + TITLE_LINE
    }
}

/// The faults, as the title names them: `ring 11 neuron "silent", ring 12 muscle 0.5`.
fn faults_line(record: &EpisodeRecord) -> String {
    let each: Vec<String> = record.faults.iter().map(|f| format!("ring {} {}", f.ring, f.kind())).collect();
    format!("faults (black frames): {}", each.join(", "))
}

/// The load scale's colour at `f` in 0..=1.
fn scale(f: f64) -> RGBColor {
    let f = if f.is_finite() { f.clamp(0.0, 1.0) } else { 0.0 } * (SCALE.len() - 1) as f64;
    let i = (f.floor() as usize).min(SCALE.len() - 2);
    let (a, b, w) = (SCALE[i], SCALE[i + 1], f - i as f64);
    let mix = |a: u8, b: u8| (f64::from(a) + w * (f64::from(b) - f64::from(a))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Levels the load is quantised to, so equal neighbours along time merge into one rectangle.
const LEVELS: f64 = 48.0;

/// Draws `record` of an episode under `policy` (named in the title) as an SVG file, written atomically.
pub fn draw_map(path: &Path, record: &EpisodeRecord, policy: &str) -> Result<(), OutputError> {
    let svg = map_svg(path, record, policy)?;
    crate::output::write_atomic(path, svg.as_bytes())
}

/// The text of [`draw_map`]'s file (`path` only names it in errors).
pub fn map_svg(path: &Path, record: &EpisodeRecord, policy: &str) -> Result<String, OutputError> {
    let frame = Frame::of(record);
    let err = |e: &dyn std::fmt::Display| OutputError::plot(path, e);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (frame.width, frame.height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (title, body) = root.split_vertically(title_height(record));
        let bolus = if record.bolus_z.first().is_some_and(|b| b.len() > 1) { "boluses" } else { "bolus" };
        let mut lines = vec![
            (format!("Spatiotemporal map, policy {policy}"), 16),
            (format!("colour = wall load (ring's mean outward radial displacement); red band = contracting ring (actuator bit); lines = {bolus} centre"), 12),
        ];
        if !record.faults.is_empty() {
            lines.push((faults_line(record), 12));
        }
        for (n, (text, size)) in lines.iter().enumerate() {
            let at = (MARGIN as i32, 6 + TITLE_LINE as i32 * n as i32);
            title
                .draw(&Text::new(text.as_str(), at, ("sans-serif", *size).into_font()))
                .map_err(|e| err(&e))?;
        }
        let (main, bar) = body.split_horizontally(WIDTH - BAR);
        let steps = record.steps().max(1);
        // Time in seconds when the scene says what a reduced unit is.
        let (step, time_axis) = match &record.units {
            Some(u) => {
                (record.dt * u.time, format!("time (s; one control step = {:.4} s)", record.dt * u.time))
            }
            None => (record.dt, format!("time (reduced time units; one control step = dt = {})", record.dt)),
        };
        let ring_axis = match &record.units {
            Some(u) => format!("ring index (ring spacing {:.2} cm)", record.spacing * u.length * 100.0),
            None => "ring index (z / ring spacing)".to_string(),
        };
        let t_end = steps as f64 * step;
        let rings = record.rings.max(1) as f64;
        let mut chart = ChartBuilder::on(&main)
            .margin(MARGIN)
            .x_label_area_size(X_LABELS)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d(0.0..t_end, rings..0.0)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(time_axis)
            .y_desc(ring_axis)
            .draw()
            .map_err(|e| err(&e))?;
        let (lo, hi) = load_range(record);
        let level = |v: f64| ((v - lo) / (hi - lo) * LEVELS).round();
        let cell = |k: usize, from: usize, to: usize, inset: f64| {
            let y = k as f64;
            ((from as f64 * step, y + inset), (to as f64 * step, y + 1.0 - inset))
        };
        for k in 0..record.rings {
            let levels: Vec<f64> = record.load.iter().map(|l| level(l[k])).collect();
            let runs = runs(&levels, |a, b| a == b);
            chart
                .draw_series(runs.iter().map(|&(from, to)| {
                    let (a, b) = cell(k, from, to, 0.0);
                    Rectangle::new([a, b], scale(levels[from] / LEVELS).filled())
                }))
                .map_err(|e| err(&e))?;
        }
        // The band: the middle third of a contracting ring's row, the load left visible above and below.
        for k in 0..record.rings {
            let on: Vec<bool> = record.contracting.iter().map(|c| c[k]).collect();
            let runs = runs(&on, |a, b| a == b);
            chart
                .draw_series(runs.iter().filter(|&&(from, _)| on[from]).map(|&(from, to)| {
                    let (a, b) = cell(k, from, to, 1.0 / 3.0);
                    Rectangle::new([a, b], CONTRACTING.filled())
                }))
                .map_err(|e| err(&e))?;
        }
        // A faulty ring's row framed above and below, over the load and the band (so a silent or
        // stuck neuron shows): filled bars 3 px high (the SVG backend strokes rectangles 1 px wide).
        let (_, top, _, bottom) = Frame::of(record).area;
        let half = 1.5 * rings / f64::from((bottom - top).max(1));
        let framed = record.faults.iter().map(|f| f.ring as usize).filter(|&k| k < record.rings);
        let edges = framed.flat_map(|k| [k as f64, k as f64 + 1.0]);
        chart
            .draw_series(edges.map(|y| Rectangle::new([(0.0, y - half), (t_end, y + half)], FAULTY.filled())))
            .map_err(|e| err(&e))?;
        let count = record.bolus_z.first().map_or(0, Vec::len);
        for i in 0..count {
            let colour = BOLUS_COLOURS[i % BOLUS_COLOURS.len()];
            let points: Vec<(f64, f64)> = record
                .bolus_z
                .iter()
                .enumerate()
                .map(|(s, z)| (s as f64 * step, z[i].rem_euclid(record.length) / record.spacing))
                .collect();
            // Broken where the bolus wraps around the periodic tube.
            let segments = runs(&points, |a, b| (a.1 - b.1).abs() < 0.5 * rings);
            for &(from, to) in &segments {
                let line = LineSeries::new(points[from..to].iter().copied(), colour.stroke_width(2));
                chart.draw_series(line).map_err(|e| err(&e))?;
            }
        }
        // The colour bar beside the cells, over their rows; the legend right of it, so it hides no cell.
        let (scale_area, legend) = bar.split_horizontally(SCALE_COLUMN);
        colour_bar(&scale_area, (lo, hi)).map_err(|e| err(&e))?;
        legend_into(&legend.margin(MARGIN, 0, 0, 0), count).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

/// Pixels per legend entry.
const LEGEND_ROW: u32 = 22;

/// The legend: the contraction band's colour, then each bolus's line.
fn legend_into<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    boluses: usize,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 12).into_font();
    let row = |n: usize| (n as u32 * LEGEND_ROW + LEGEND_ROW) as i32;
    let y = row(0);
    area.draw(&Rectangle::new([(4, y - 5), (24, y + 5)], CONTRACTING.filled()))?;
    area.draw(&Text::new("contracting (actuator bit)", (30, y - 6), font.clone()))?;
    for i in 0..boluses {
        let (y, colour) = (row(i + 1), BOLUS_COLOURS[i % BOLUS_COLOURS.len()]);
        area.draw(&PathElement::new([(4, y), (24, y)], colour.stroke_width(2)))?;
        area.draw(&Text::new(format!("bolus {} centre", i + 1), (30, y - 6), font.clone()))?;
    }
    Ok(())
}

/// The load scale beside the map, labelled in length units.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    (lo, hi): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    // The margins of the cells' chart above and below (it has its time labels below), so the
    // bar spans exactly the cells' rows and its end labels have room in the picture.
    let mut chart = ChartBuilder::on(area)
        .margin_top(MARGIN)
        .margin_bottom(MARGIN + X_LABELS)
        .margin_left(SCALE_LEFT)
        .margin_right(MARGIN)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    // The cells' chart's label size (plotters' default scales with the narrow column).
    let font = ("sans-serif", 12).into_font();
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(font.clone())
        .axis_desc_style(font)
        .y_desc("outward radial displacement")
        .draw()?;
    let n = 64;
    chart.draw_series((0..n).map(|i| {
        let (a, b) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
        Rectangle::new([(0.0, lo + a * (hi - lo)), (1.0, lo + b * (hi - lo))], scale(a).filled())
    }))?;
    Ok(())
}

/// The load scale's span: the smallest and largest load of `record`, and the rest (0) within it
/// (a unit span around it for an episode at rest).
fn load_range(record: &EpisodeRecord) -> (f64, f64) {
    let values = record.load.iter().flatten().copied().filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (lo, hi) = (lo.min(0.0), hi.max(0.0));
    if hi > lo {
        (lo, hi)
    } else {
        (-0.5, 0.5)
    }
}

/// The maximal runs `from..to` of `items` whose neighbours are `same`.
fn runs<T>(items: &[T], same: impl Fn(&T, &T) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut from = 0;
    for i in 1..=items.len() {
        if i == items.len() || !same(&items[i - 1], &items[i]) {
            if i > from {
                out.push((from, i));
            }
            from = i;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::runs;

    #[test]
    fn runs_split_where_neighbours_differ() {
        assert_eq!(runs(&[1, 1, 2, 2, 2, 1], |a, b| a == b), vec![(0, 2), (2, 5), (5, 6)]);
        assert!(runs::<u8>(&[], |a, b| a == b).is_empty());
    }
}
