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
    /// (z wrapped, radius) of every bead of every bolus.
    beads: Vec<(f64, f64)>,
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
        let beads =
            plant.beads().iter().map(|b| (b.position.z.rem_euclid(length), 0.5 * b.diameter)).collect();
        Snapshot { time: plant.time(), wall, beads }
    }
}

/// Draws `snapshots` of a tube of length `length` as an SVG file, written
/// atomically: a picture that fails half way leaves the previous one.
pub fn draw_tube(path: &Path, snapshots: &[Snapshot], plant: &Oesophagus) -> Result<(), OutputError> {
    let mut svg = String::new();
    draw_tube_into(&mut svg, path, snapshots, plant)?;
    crate::output::write_atomic(path, svg.as_bytes())
}

/// [`draw_tube`]'s drawing, into `svg` (`path` only names it in errors).
fn draw_tube_into(
    svg: &mut String,
    path: &Path,
    snapshots: &[Snapshot],
    plant: &Oesophagus,
) -> Result<(), OutputError> {
    let scene = plant.scene();
    let rows = snapshots.len().max(1);
    let half = (scene.radius + scene.thickness).max(0.5 * widest(plant)) + 0.2;
    // Rows as tall as it takes for one length unit to span the same pixels
    // along z and x, so that circles are drawn to scale.
    // The x label area holds the tick labels and, below them, the axis name "z".
    let (width, margin, y_labels, x_labels, caption) = (900u32, 8u32, 40u32, 40u32, 24u32);
    let plot_width = width - 2 * margin - y_labels;
    let px_per_unit = f64::from(plot_width) / scene.length;
    let row_height = (2.0 * half * px_per_unit).ceil() as u32 + 2 * margin + x_labels + caption;
    let root = SVGBackend::with_string(svg, (width, row_height * rows as u32 + 40)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| OutputError::plot(path, e);
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (title, body) = root.split_vertically(40);
    let heading = format!("{} (x-z section; red = contracting ring)", in_the_tube(plant));
    title.titled(&heading, ("sans-serif", 20).into_font()).map_err(|e| err(&e))?;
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
        for &(bead_z, r) in &snap.beads {
            for shift in [-scene.length, 0.0, scene.length] {
                let z = bead_z + shift;
                if (z + r) > 0.0 && (z - r) < scene.length {
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            (z, 0.0),
                            radius_px(r),
                            RGBColor(70, 130, 180).mix(0.6).filled(),
                        )))
                        .map_err(|e| err(&e))?;
                }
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

/// What the pictures' titles call the boluses: "Bolus in the tube" for one
/// (of however many beads), "2 boluses in the tube" for two.
fn in_the_tube(plant: &Oesophagus) -> String {
    match plant.bolus_count() {
        1 => "Bolus in the tube".to_string(),
        n => format!("{n} boluses in the tube"),
    }
}

/// The largest bead diameter of the plant's boluses (the shorthand's bolus_diameter for one).
fn widest(plant: &Oesophagus) -> f64 {
    plant.beads().iter().map(|b| b.diameter).fold(0.0, f64::max)
}

/// Seconds of animation per frame.
pub const FRAME_SECONDS: f64 = 0.1;

/// Writes `frames` as one animated SVG (SMIL `<animate>`, which browsers
/// play): the x-z section of the tube with every wall particle's position
/// and colour and the bolus's position changing frame by frame, looping.
pub fn animate_tube(path: &Path, frames: &[Snapshot], plant: &Oesophagus) -> Result<(), OutputError> {
    let svg = animation_svg(frames, plant);
    crate::output::write_atomic(path, svg.as_bytes())
}

/// The text of [`animate_tube`]'s file.
pub fn animation_svg(frames: &[Snapshot], plant: &Oesophagus) -> String {
    use std::fmt::Write as _;
    let scene = plant.scene();
    let half = (scene.radius + scene.thickness).max(0.5 * widest(plant)) + 0.2;
    let (width, margin, top) = (900.0, 20.0, 50.0);
    let scale = (width - 2.0 * margin) / scene.length;
    let height = top + 2.0 * half * scale + 2.0 * margin;
    let px = |z: f64| margin + z * scale;
    let py = |x: f64| top + margin + (half - x) * scale;
    let dur = FRAME_SECONDS * frames.len().max(1) as f64;
    // One value per frame, the attribute stepping from one to the next.
    let animate = |out: &mut String, attribute: &str, values: &mut dyn Iterator<Item = String>| {
        let values: Vec<String> = values.collect();
        let _ = write!(
            out,
            "<animate attributeName=\"{attribute}\" dur=\"{dur:.3}s\" repeatCount=\"indefinite\" \
             calcMode=\"discrete\" values=\"{}\"/>",
            values.join(";")
        );
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" \
         viewBox=\"0 0 {width:.0} {height:.0}\" data-frames=\"{}\">",
        frames.len()
    );
    let _ = writeln!(out, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let (t0, t1) = match (frames.first(), frames.last()) {
        (Some(a), Some(b)) => (a.time, b.time),
        _ => (0.0, 0.0),
    };
    let _ = writeln!(
        out,
        "<text x=\"{margin}\" y=\"24\" font-family=\"sans-serif\" font-size=\"18\">{}, \
         t = {t0:.2} .. {t1:.2} in {} frames (x-z section; red = contracting ring)</text>",
        in_the_tube(plant),
        frames.len()
    );
    // The time as a bar under the title.
    let _ = write!(out, "<rect x=\"{margin}\" y=\"32\" height=\"4\" fill=\"rgb(70,130,180)\" width=\"0\">");
    let span = (t1 - t0).max(f64::MIN_POSITIVE);
    animate(
        &mut out,
        "width",
        &mut frames.iter().map(|f| format!("{:.1}", (f.time - t0) / span * (width - 2.0 * margin))),
    );
    let _ = writeln!(out, "</rect>");
    let _ = writeln!(
        out,
        "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"black\"/>",
        px(0.0),
        py(half),
        scene.length * scale,
        2.0 * half * scale
    );
    // Every bead of every bolus: the first is `bolus`, the others `bolus-bead-K`.
    let beads = frames.iter().map(|f| f.beads.len()).min().unwrap_or(0);
    for k in 0..beads {
        let at = |f: &Snapshot| f.beads.get(k).copied().unwrap_or((0.0, 0.0));
        let (z, r) = frames.first().map_or((0.0, 0.0), at);
        let id = if k == 0 { "bolus".to_string() } else { format!("bolus-bead-{k}") };
        let _ = write!(
            out,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.1}\" fill=\"rgb(70,130,180)\" fill-opacity=\"0.6\" \
             id=\"{id}\">",
            px(z),
            py(0.0),
            r * scale
        );
        animate(&mut out, "cx", &mut frames.iter().map(|f| format!("{:.1}", px(at(f).0))));
        let _ = writeln!(out, "</circle>");
    }
    let particles = frames.iter().map(|f| f.wall.len()).min().unwrap_or(0);
    let wall_r = (0.5 * scene.thickness * scale).max(1.0);
    for i in 0..particles {
        let at = |f: &Snapshot| f.wall.get(i).copied().unwrap_or((0.0, 0.0, false));
        // The first frame as plain attributes too, for viewers that do not play SMIL.
        let (z, x, contracting) = frames.first().map_or((0.0, 0.0, false), at);
        let fill = if contracting { "red" } else { "rgb(90,90,90)" };
        let _ =
            write!(out, "<circle r=\"{wall_r:.1}\" cx=\"{:.1}\" cy=\"{:.1}\" fill=\"{fill}\">", px(z), py(x));
        animate(&mut out, "cx", &mut frames.iter().map(|f| format!("{:.1}", px(at(f).0))));
        animate(&mut out, "cy", &mut frames.iter().map(|f| format!("{:.1}", py(at(f).1))));
        animate(
            &mut out,
            "fill",
            &mut frames.iter().map(|f| if at(f).2 { "red".to_string() } else { "rgb(90,90,90)".to_string() }),
        );
        let _ = writeln!(out, "</circle>");
    }
    out.push_str("</svg>\n");
    out
}
