//! `sweep merge`: the committed cells of a sweep directory as one tidy CSV
//! (one row per grid point and seed) and a plot of the test ratio against
//! the grid's first key, both committed together into the directory.

use super::grid::label;
use super::{read_json, Plan, SweepError, CELLS_DIR, PLAN_FILE};
use crate::output::{OutputError, Results};
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The merged table's name in the sweep directory.
pub const CSV_FILE: &str = "sweep.csv";
/// The plot's name in the sweep directory.
pub const SVG_FILE: &str = "sweep.svg";

/// The shipped table's test-set score, as `summary.json` holds it.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
pub struct TestScore {
    /// Mean dz over the human window's on the test set.
    pub ratio: f64,
    /// Mean dz.
    pub mean_dz: f64,
    /// The human window's mean dz.
    pub human_mean_dz: f64,
    /// The smallest dz.
    pub worst_dz: f64,
    /// Share of test episodes propelled.
    pub propelled_share: f64,
    /// Test episodes.
    pub episodes: usize,
}

#[derive(Deserialize)]
struct SummaryTest {
    shipped: TestScore,
}

#[derive(Deserialize)]
struct SummaryFile {
    test: SummaryTest,
}

/// One row of the merged table.
#[derive(Clone, Debug, PartialEq)]
pub struct MergedRow {
    /// The grid keys' values (labels: no quotes).
    pub values: Vec<String>,
    /// The seed.
    pub seed: u64,
    /// The shipped table's test-set score.
    pub test: TestScore,
    /// The shipped table, relative to the sweep directory.
    pub table: String,
}

/// What `merge` wrote.
#[derive(Clone, Debug)]
pub struct Merged {
    /// The grid's keys.
    pub keys: Vec<String>,
    /// One row per cell, in the sweep's order.
    pub rows: Vec<MergedRow>,
    /// The CSV.
    pub csv: PathBuf,
    /// The plot.
    pub svg: PathBuf,
}

/// A CSV record: the key columns, then the fixed ones.
#[derive(Serialize)]
struct Record<'a> {
    values: &'a [String],
    seed: u64,
    test_ratio: f64,
    mean_dz: f64,
    human_mean_dz: f64,
    worst_dz: f64,
    propelled_share: f64,
    test_episodes: usize,
    table: &'a str,
}

/// The columns after the keys.
const COLUMNS: [&str; 8] = [
    "seed",
    "test_ratio",
    "mean_dz",
    "human_mean_dz",
    "worst_dz",
    "propelled_share",
    "test_episodes",
    "table",
];

/// The merged table as CSV text.
pub fn csv_text(keys: &[String], rows: &[MergedRow]) -> Result<Vec<u8>, csv::Error> {
    let mut writer = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    writer.write_record(keys.iter().map(String::as_str).chain(COLUMNS))?;
    for row in rows {
        writer.serialize(Record {
            values: &row.values,
            seed: row.seed,
            test_ratio: row.test.ratio,
            mean_dz: row.test.mean_dz,
            human_mean_dz: row.test.human_mean_dz,
            worst_dz: row.test.worst_dz,
            propelled_share: row.test.propelled_share,
            test_episodes: row.test.episodes,
            table: &row.table,
        })?;
    }
    writer.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

/// Merges the sweep in `dir`: every planned cell must have its committed result.
pub fn merge(dir: &Path) -> Result<Merged, SweepError> {
    let plan_path = dir.join(PLAN_FILE);
    if !plan_path.exists() {
        return Err(SweepError::Read {
            path: plan_path,
            reason: "no sweep plan: not a sweep directory (the --out of `peristalsis sweep`)".into(),
        });
    }
    let plan: Plan = read_json(&plan_path)?;
    let mut rows = Vec::with_capacity(plan.cells.len());
    let mut missing = Vec::new();
    for cell in &plan.cells {
        let cell_dir = Path::new(CELLS_DIR).join(&cell.name);
        let summary = dir.join(&cell_dir).join("summary.json");
        // A cell counts once its commit moved the record in (the record is moved last).
        if !dir.join(&cell_dir).join(super::CELL_FILE).exists() {
            missing.push(cell.name.clone());
            continue;
        }
        let file: SummaryFile = read_json(&summary)?;
        rows.push(MergedRow {
            values: cell.values.iter().map(|v| label(v).to_string()).collect(),
            seed: cell.seed,
            test: file.test.shipped,
            table: cell_dir.join("q_table.json").display().to_string(),
        });
    }
    if let Some(first) = missing.first() {
        return Err(SweepError::Missing {
            missing: missing.len(),
            cells: plan.cells.len(),
            first: first.clone(),
        });
    }
    let mut results = Results::open(dir)?;
    let csv_path = dir.join(CSV_FILE);
    let text = csv_text(&plan.keys, &rows)
        .map_err(|e| OutputError::io(&csv_path, std::io::Error::other(e.to_string())))?;
    results.write(Path::new(CSV_FILE), &text)?;
    let svg_stage = results.stage(Path::new(SVG_FILE))?;
    draw(&svg_stage, &plan.keys, &rows)?;
    results.commit()?;
    Ok(Merged { keys: plan.keys, rows, csv: csv_path, svg: dir.join(SVG_FILE) })
}

/// Ratio against the first key: one series per combination of the other
/// keys, each seed a point, the mean over seeds a line; the human window at 1.
fn draw(path: &Path, keys: &[String], rows: &[MergedRow]) -> Result<(), OutputError> {
    let err = |e: &dyn std::fmt::Display| OutputError::plot(path, e);
    let first_values: Vec<&str> = {
        let mut seen: Vec<&str> = Vec::new();
        for r in rows {
            if let Some(v) = r.values.first() {
                if !seen.contains(&v.as_str()) {
                    seen.push(v);
                }
            }
        }
        seen
    };
    let numeric: Option<Vec<f64>> = first_values.iter().map(|v| v.parse::<f64>().ok()).collect();
    // x: the value itself when every value is a number, else its position.
    let x_of = |v: &str| -> f64 {
        let position = first_values.iter().position(|f| *f == v).unwrap_or(0) as f64;
        match &numeric {
            Some(_) => v.parse().unwrap_or(position),
            None => position,
        }
    };
    let mut series: BTreeMap<String, BTreeMap<u64, Vec<(f64, f64)>>> = BTreeMap::new();
    for r in rows {
        let rest: Vec<String> = keys.iter().zip(&r.values).skip(1).map(|(k, v)| format!("{k}={v}")).collect();
        let x = x_of(r.values.first().map_or("", String::as_str));
        let by_x = series.entry(rest.join(", ")).or_default();
        by_x.entry(x.to_bits()).or_default().push((x, r.test.ratio));
    }
    let xs: Vec<f64> = rows.iter().map(|r| x_of(r.values.first().map_or("", String::as_str))).collect();
    let ys = rows.iter().map(|r| r.test.ratio).chain([1.0]).filter(|y| y.is_finite());
    let (x_lo, x_hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let (y_lo, y_hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    let (x_lo, x_hi) = if x_lo.is_finite() { (x_lo, x_hi) } else { (0.0, 1.0) };
    let x_pad = if x_hi > x_lo { 0.05 * (x_hi - x_lo) } else { 0.5_f64.max(0.05 * x_lo.abs()) };
    let y_pad = 0.05 * (y_hi - y_lo).max(0.1);
    let root = SVGBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let first_key = keys.first().map_or("", String::as_str);
    let title =
        format!("Sweep: test-set ratio to the human window against {first_key} ({} cells)", rows.len());
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d((x_lo - x_pad)..(x_hi + x_pad), (y_lo - y_pad)..(y_hi + y_pad))
        .map_err(|e| err(&e))?;
    let labels = first_values.clone();
    let formatter = move |x: &f64| match &numeric {
        Some(_) => format!("{x}"),
        None => {
            let i = x.round();
            if (x - i).abs() < 1e-9 && i >= 0.0 {
                labels.get(i as usize).map_or_else(String::new, |l| l.to_string())
            } else {
                String::new()
            }
        }
    };
    chart
        .configure_mesh()
        .x_desc(first_key)
        .y_desc("test ratio (shipped table / human window)")
        .x_label_formatter(&formatter)
        .y_label_formatter(&|y| format!("{y:.2}"))
        .light_line_style(WHITE)
        .draw()
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new([(x_lo - x_pad, 1.0), (x_hi + x_pad, 1.0)], BLACK.mix(0.4)))
        .map_err(|e| err(&e))?
        .label("human window")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.mix(0.4)));
    for (i, (name, by_x)) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let points: Vec<(f64, f64)> = by_x.values().flatten().copied().collect();
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled()))).map_err(|e| err(&e))?;
        let mut means: Vec<(f64, f64)> = by_x
            .values()
            .filter_map(|ps| {
                let x = ps.first()?.0;
                Some((x, ps.iter().map(|p| p.1).sum::<f64>() / ps.len() as f64))
            })
            .collect();
        means.sort_by(|a, b| a.0.total_cmp(&b.0));
        let legend = if name.is_empty() { "mean over seeds".to_string() } else { name.clone() };
        chart
            .draw_series(LineSeries::new(means, color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(legend)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
