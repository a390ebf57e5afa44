//! Log-log charts for the report.

use crate::output::OutputError;
use plotters::prelude::*;
use std::path::Path;

/// One series: points joined by a line (or markers only).
pub struct Series {
    pub label: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64)>,
    /// Join the points with a line.
    pub line: bool,
    /// Dashed-looking (thin, lighter) line: a secondary measure.
    pub secondary: bool,
}

/// The palette (Tableau's ten), by series index: up to ten series get a colour each.
pub fn color(i: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(23, 190, 207),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
    ];
    C[i % C.len()]
}

/// Widens a log axis to span at least `decades`, about its middle, so that
/// it has tick labels (one within a decade has none).
fn at_least_decades((lo, hi): (f64, f64), decades: f64) -> (f64, f64) {
    let span = (hi / lo).log10();
    if span >= decades {
        return (lo, hi);
    }
    let grow = 10f64.powf(0.5 * (decades - span));
    (lo / grow, hi * grow)
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(l, h), v| (l.min(v), h.max(v)));
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    let (lo, hi) = if hi <= lo { (lo / 2.0, hi * 2.0) } else { (lo, hi) };
    (lo / 1.6, hi * 1.6)
}

/// Draws `series` on log-log axes; `diagonal` adds the line y = x.
pub fn loglog(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    diagonal: bool,
) -> Result<(), OutputError> {
    let err = |e: &dyn std::fmt::Display| OutputError::plot(path, e);
    let root = SVGBackend::new(path, (760, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (mut x0, mut x1) =
        at_least_decades(range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0))), 1.3);
    let (mut y0, mut y1) =
        at_least_decades(range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1))), 1.3);
    if diagonal {
        (x0, x1) = (x0.min(y0), x1.max(y1));
        (y0, y1) = (x0, x1);
    } else {
        // Headroom for the legend (upper right), above every point.
        y1 *= (y1 / y0).powf(0.4);
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 17))
        .margin(12)
        // Room for the half of the last x tick label that lies past the axis.
        .margin_right(36)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        // Short labels: a log axis ticks at 1..9 x 10^k, which crowd near 10^(k+1).
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|e| err(&e))?;
    if diagonal {
        chart
            .draw_series(LineSeries::new([(x0, x0), (x1, x1)], BLACK.mix(0.4)))
            .map_err(|e| err(&e))?
            .label("y = x")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.mix(0.4)));
    }
    for s in series {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0)
            .collect();
        let color = s.color;
        let style = if s.secondary { color.mix(0.55).stroke_width(1) } else { color.stroke_width(2) };
        if s.line {
            chart.draw_series(LineSeries::new(pts.clone(), style)).map_err(|e| err(&e))?;
        }
        let marker = if s.secondary { 3 } else { 4 };
        let drawn = if s.secondary {
            chart.draw_series(pts.iter().map(|&p| Cross::new(p, marker, color.stroke_width(1))))
        } else {
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, marker, color.filled())))
        };
        // The legend shows what the plot shows: the marker, on a line only where the points are joined.
        let (line, secondary) = (s.line, s.secondary);
        drawn.map_err(|e| err(&e))?.label(s.label.clone()).legend(move |(x, y)| {
            let path = PathElement::new(if line { vec![(x, y), (x + 16, y)] } else { vec![] }, style);
            let mark: DynElement<'static, _, _> = if secondary {
                Cross::new((x + 8, y), marker, color.stroke_width(1)).into_dyn()
            } else {
                Circle::new((x + 8, y), marker, color.filled()).into_dyn()
            };
            EmptyElement::at((0, 0)) + path + mark
        });
    }
    chart
        .configure_series_labels()
        .position(if diagonal { SeriesLabelPosition::LowerRight } else { SeriesLabelPosition::UpperRight })
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
