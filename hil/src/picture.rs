//! The tube as a picture (like the paper's Fig. 9): longitudinal sections of
//! the tube and bolus at a few moments of an episode, stacked top to bottom.

use crate::output::OutputError;
use controller::ActuatorWord;
use plant::Oesophagus;
use plotters::prelude::*;
use std::path::Path;

/// What one moment of the picture shows, copied out of the plant.
#[derive(Clone, Debug)]
pub struct Snapshot {
    time: f64,
    /// (z wrapped, x, ring contracts) of the particles in the x-z section.
    wall: Vec<(f64, f64, bool)>,
    bolus_z: f64,
}

impl Snapshot {
    /// The particles nearest the x-z plane (angles 0 and pi) and the bolus.
    pub fn of(plant: &Oesophagus, word: ActuatorWord) -> Snapshot {
        let scene = plant.scene();
        let n = scene.particles_per_ring as usize;
        let length = scene.length;
        let wall = plant
            .membrane_positions()
            .iter()
            .enumerate()
            .filter(|(i, _)| i % n == 0 || (n.is_multiple_of(2) && i % n == n / 2))
            .map(|(i, p)| (p.z.rem_euclid(length), p.x, word.contracts((i / n) as u32)))
            .collect();
        Snapshot { time: plant.time(), wall, bolus_z: plant.bolus_position().z.rem_euclid(length) }
    }
}

/// Draws `snapshots` of a tube of length `length` as an SVG file.
pub fn draw_tube(path: &Path, snapshots: &[Snapshot], plant: &Oesophagus) -> Result<(), OutputError> {
    let scene = plant.scene();
    let rows = snapshots.len().max(1);
    let half = (scene.radius + scene.thickness).max(0.5 * scene.bolus_diameter) + 0.2;
    // Rows as tall as it takes for one length unit to span the same pixels
    // along z and x, so that circles are drawn to scale.
    let (width, margin, y_labels, x_labels, caption) = (900u32, 8u32, 40u32, 22u32, 24u32);
    let plot_width = width - 2 * margin - y_labels;
    let px_per_unit = f64::from(plot_width) / scene.length;
    let row_height = (2.0 * half * px_per_unit).ceil() as u32 + 2 * margin + x_labels + caption;
    let root = SVGBackend::new(path, (width, row_height * rows as u32 + 40)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| OutputError::plot(path, e);
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (title, body) = root.split_vertically(40);
    title
        .titled("Bolus in the tube (x-z section; red = contracting ring)", ("sans-serif", 20).into_font())
        .map_err(|e| err(&e))?;
    for (area, snap) in body.split_evenly((rows, 1)).iter().zip(snapshots) {
        let mut chart = ChartBuilder::on(area)
            .margin(margin)
            .caption(format!("t = {:.2}", snap.time), ("sans-serif", 14))
            .x_label_area_size(x_labels)
            .y_label_area_size(y_labels)
            .build_cartesian_2d(0.0..scene.length, -half..half)
            .map_err(|e| err(&e))?;
        chart.configure_mesh().disable_mesh().x_desc("z").y_desc("x").draw().map_err(|e| err(&e))?;
        let radius_px = |r: f64| (r * px_per_unit).round().max(1.0) as i32;
        for shift in [-scene.length, 0.0, scene.length] {
            let z = snap.bolus_z + shift;
            if (z + 0.5 * scene.bolus_diameter) > 0.0 && (z - 0.5 * scene.bolus_diameter) < scene.length {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (z, 0.0),
                        radius_px(0.5 * scene.bolus_diameter),
                        RGBColor(70, 130, 180).mix(0.6).filled(),
                    )))
                    .map_err(|e| err(&e))?;
            }
        }
        chart
            .draw_series(snap.wall.iter().map(|&(z, x, contracting)| {
                let colour = if contracting { RED } else { RGBColor(90, 90, 90) };
                Circle::new((z, x), radius_px(0.5 * scene.thickness), colour.filled())
            }))
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}
