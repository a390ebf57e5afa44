//! `simulate --map` looked at as a person would: the SVG rendered to pixels
//! (resvg), the contraction band found on the rows of the rings that
//! contracted and nowhere else, the bolus's line where the bolus was.

use assert_cmd::Command;
use hil::motility::EpisodeRecord;
use hil::sil::choice::Choice;
use hil::viz::map::{Frame, BOLUS_COLOURS, CONTRACTING};
use plant::{Oesophagus, Scene};
use plotters::style::RGBColor;

const STEPS: usize = 40;

/// What the plant did in the episode, read from the plant (not from the picture).
struct Truth {
    /// Per applied step, each ring's actuator bit.
    contracting: Vec<Vec<bool>>,
    /// Per moment (start, then each step), the bolus's ring coordinate (z wrapped / ring spacing).
    bolus: Vec<f64>,
    frame: Frame,
    rings: usize,
}

/// The human window's episode of `STEPS` steps from the default start (bolus_z0 = 4.2, ring 10.5).
fn truth() -> Truth {
    let scene = Scene::default().with_override(&format!("steps={STEPS}")).unwrap();
    let policy = Choice::parse("human", &scene).unwrap();
    let mut plant = Oesophagus::new(&scene).unwrap();
    let mut record = EpisodeRecord::new(&plant);
    let (mut contracting, mut bolus) = (Vec::new(), Vec::new());
    let rings = scene.rings as usize;
    hil::run_episode(&mut plant, &mut policy.controller(), |m| {
        let word = m.actuator();
        record.record(m.plant, word);
        if m.step.is_some() {
            contracting.push((0..rings).map(|k| word.contracts(k as u32)).collect());
        }
        bolus.push(m.plant.bolus_z_of(0).rem_euclid(scene.length) / scene.ring_spacing());
    })
    .unwrap();
    Truth { contracting, bolus, frame: Frame::of(&record), rings }
}

/// `simulate --map`'s file of the same episode (of a scene changed by `extra` flags).
fn svg(extra: &[&str]) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.svg");
    let steps = format!("steps={STEPS}");
    let args = ["simulate", "--set", &steps, "--policy", "human", "--map", path.to_str().unwrap()];
    let out = Command::cargo_bin("peristalsis").unwrap().args(args).args(extra).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::read(&path).unwrap()
}

/// `simulate --map` of the same episode, rendered: width, height, RGBA.
fn rendered() -> (u32, u32, Vec<u8>) {
    render(&svg(&[]))
}

/// An SVG's pixels: width, height, RGBA.
fn render(svg: &[u8]) -> (u32, u32, Vec<u8>) {
    let tree = resvg::usvg::Tree::from_data(svg, &Default::default(), &Default::default()).unwrap();
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(&tree, Default::default(), &mut pixmap.as_mut());
    if let Ok(keep) = std::env::var("MAP_TEST_PNG") {
        pixmap.save_png(keep).unwrap();
    }
    (size.width(), size.height(), pixmap.data().to_vec())
}

struct Picture {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Picture {
    fn near(&self, (x, y): (i32, i32), colour: RGBColor, tolerance: i32) -> bool {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 {
            return false;
        }
        let i = 4 * (y as usize * self.width as usize + x as usize);
        let p = &self.rgba[i..i + 3];
        let d = |a: u8, b: u8| (i32::from(a) - i32::from(b)).abs();
        d(p[0], colour.0) + d(p[1], colour.1) + d(p[2], colour.2) <= tolerance
    }
}

impl Truth {
    /// The pixel x of time `steps` control steps in.
    fn x(&self, steps: f64) -> i32 {
        let (left, _, right, _) = self.frame.area;
        left + (steps / STEPS as f64 * f64::from(right - left)).round() as i32
    }

    /// The pixel y of ring coordinate `ring` (ring k spans k..k+1, ring 0 at the top).
    fn y(&self, ring: f64) -> i32 {
        let (_, top, _, bottom) = self.frame.area;
        top + (ring / self.rings as f64 * f64::from(bottom - top)).round() as i32
    }
}

#[test]
fn the_band_lies_on_the_contracting_rings_and_the_line_on_the_bolus() {
    let truth = truth();
    let (width, height, rgba) = rendered();
    assert_eq!((width, height), (truth.frame.width, truth.frame.height));
    let picture = Picture { width, height, rgba };

    // The band: at every step, each ring's cell centre is red exactly where that ring contracted.
    let mut red = 0;
    for (j, word) in truth.contracting.iter().enumerate() {
        let x = truth.x(j as f64 + 0.5);
        let bolus_y = truth.y(0.5 * (truth.bolus[j] + truth.bolus[j + 1]));
        for (k, &on) in word.iter().enumerate() {
            let y = truth.y(k as f64 + 0.5);
            if (y - bolus_y).abs() <= 3 {
                continue; // the bolus's line is drawn over the band
            }
            let seen = picture.near((x, y), CONTRACTING, 12);
            assert_eq!(seen, on, "step {} ring {k}: contracting {on}, red in the picture {seen}", j + 1);
            red += usize::from(seen);
        }
    }
    assert!(red >= STEPS, "the human window contracts two rings a step; {red} red cells");

    // The line: near the bolus's ring at its time, and not in the same column rows away.
    let bolus = BOLUS_COLOURS[0];
    for s in [5, 15, 25, 35] {
        let (x, y) = (truth.x(s as f64), truth.y(truth.bolus[s]));
        let near = (-3..=3).flat_map(|dx| (-3..=3).map(move |dy| (x + dx, y + dy)));
        assert!(
            near.into_iter().any(|p| picture.near(p, bolus, 60)),
            "step {s}: no bolus line near ({x}, {y})"
        );
        let (_, top, _, bottom) = truth.frame.area;
        let far = (top..bottom).filter(|&py| (py - y).abs() > truth.y(3.0) - truth.y(0.0));
        for py in far {
            assert!(!picture.near((x, py), bolus, 60), "step {s}: bolus colour at y {py}, the bolus at {y}");
        }
    }
}

#[test]
fn an_unwritable_map_is_an_error_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-such-dir").join("map.svg");
    let args = ["simulate", "--set", "steps=2", "--map", path.to_str().unwrap()];
    let out = Command::cargo_bin("peristalsis").unwrap().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("--map") && stderr.contains("map.svg"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// The colour bar spans the cells' rows exactly (darkest at the top row, lightest at the bottom
/// one, white just outside), so its end labels lie inside the picture.
#[test]
fn the_colour_bar_spans_the_cells_rows_and_every_label_shows() {
    let truth = truth();
    let (width, height, rgba) = rendered();
    let picture = Picture { width, height, rgba };
    let (area, bar) = (truth.frame.area, truth.frame.bar);
    assert_eq!((bar.1, bar.3), (area.1, area.3), "the bar's rows are the cells'");
    let x = (bar.0 + bar.2) / 2;
    let (darkest, lightest) = (RGBColor(8, 48, 107), RGBColor(247, 251, 255));
    let white = RGBColor(255, 255, 255);
    assert!(picture.near((x, bar.1 + 2), darkest, 16), "no darkest colour at the bar's top");
    assert!(picture.near((x, bar.3 - 2), lightest, 4), "no lightest colour at the bar's bottom");
    assert!(picture.near((x, bar.1 - 3), white, 2) && picture.near((x, bar.3 + 3), white, 2));
    // Every text's baseline lies inside the picture, with room for its descent.
    let svg = String::from_utf8(svg(&[])).unwrap();
    let mut texts = 0;
    for tag in svg.split("<text").skip(1) {
        let y = tag.split(" y=\"").nth(1).and_then(|r| r.split('"').next()).unwrap();
        let y: f64 = y.parse().unwrap();
        assert!(y > 0.0 && y < f64::from(height) - 2.0, "a label at y {y}, the picture {height} high");
        texts += 1;
    }
    assert!(texts > 10, "{texts} labels");
}

/// A faulty ring's row is framed in black, top and bottom edge across the
/// whole episode, and the title names the fault; a healthy ring's edge is not.
#[test]
fn a_faulty_rings_row_is_framed_and_named() {
    let faults = r#"faults=[{ ring = 15, neuron = "stuck" }, { ring = 4, muscle = 0.5 }]"#;
    let svg = svg(&["--set", faults]);
    let text = String::from_utf8_lossy(&svg);
    assert!(text.contains("faults (black frames): ring 15 neuron"), "the title names the faults");
    assert!(text.contains("ring 4 muscle 0.5"));
    let (width, height, rgba) = render(&svg);
    let picture = Picture { width, height, rgba };
    let scene = Scene::default().with_overrides(&[&format!("steps={STEPS}"), faults]).unwrap();
    let record = EpisodeRecord::new(&Oesophagus::new(&scene).unwrap());
    let truth = Truth { frame: Frame::of(&record), ..truth() };
    let black = RGBColor(0, 0, 0);
    // Within two pixels of the edge: the 3-px stroke is centred on it (the load's lightest
    // blues, where these frames lie, are ~700 away from black).
    let dark = |x: i32, ring: f64| (-2..=2).any(|dy| picture.near((x, truth.y(ring) + dy), black, 150));
    for step in [3.0, 12.5, 20.0, 31.0, 38.0] {
        let x = truth.x(step);
        for edge in [15.0, 16.0, 4.0, 5.0] {
            assert!(dark(x, edge), "no black edge of ring {} at step {step}", edge as i32);
        }
        for edge in [8.0, 11.0, 18.0] {
            assert!(!dark(x, edge), "a black edge at healthy ring boundary {edge} at step {step}");
        }
    }
}
