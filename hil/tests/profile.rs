//! The seed study's performance profile (issue 24), rendered to pixels (resvg): what a person
//! sees is a curve at the top (every run above) at low thresholds that falls to the bottom (no
//! run above) between the lowest and the highest ratio, at those ratios' x positions, and the
//! ceiling's vertical line at its own.

use hil::viz::profile::Profile;
use std::path::Path;

/// An SVG's pixels: width, height, RGBA.
fn render(svg: &[u8]) -> (u32, u32, Vec<u8>) {
    let tree = resvg::usvg::Tree::from_data(svg, &Default::default(), &Default::default()).unwrap();
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(&tree, Default::default(), &mut pixmap.as_mut());
    if let Ok(keep) = std::env::var("PROFILE_TEST_PNG") {
        pixmap.save_png(keep).unwrap();
    }
    (size.width(), size.height(), pixmap.data().to_vec())
}

#[test]
fn the_profile_falls_from_every_run_to_none_at_the_right_thresholds() {
    // Four seeds x eight episodes, ratios evenly from 1.0 to 1.2; the ceiling at 1.3.
    let runs: Vec<Vec<f64>> =
        (0..4).map(|s| (0..8).map(|e| 1.0 + 0.2 * f64::from(s * 8 + e) / 31.0).collect()).collect();
    let profile = Profile::of(&runs, Some(1.3), 200);
    let (x0, x1) = (profile.thresholds[0], *profile.thresholds.last().unwrap());
    assert_eq!(x0, 0.0);
    assert!((x1 - 1.43).abs() < 1e-9, "10% past the ceiling: {x1}");
    let svg = profile.svg(Path::new("profile.svg"), "test").unwrap();
    let (w, h, px) = render(svg.as_bytes());
    let at = |x: u32, y: u32| {
        let i = 4 * (y * w + x) as usize;
        (px[i], px[i + 1], px[i + 2])
    };
    let blue = |(r, g, b): (u8, u8, u8)| b > 200 && r < 80 && g < 80;
    let red = |(r, g, b): (u8, u8, u8)| r > 200 && g < 80 && b < 80;
    // The curve's highest pixel in each column (the legend, lower left, is below it).
    let curve: Vec<Option<u32>> = (0..w).map(|x| (0..h).find(|&y| blue(at(x, y)))).collect();
    let left = curve.iter().position(Option::is_some).unwrap() as u32;
    let right = curve.iter().rposition(Option::is_some).unwrap() as u32;
    let column = |t: f64| left + ((t - x0) / (x1 - x0) * f64::from(right - left)).round() as u32;
    let y = |t: f64| curve[column(t) as usize].unwrap_or_else(|| panic!("no curve at {t}"));
    let (top, bottom) = (y(0.5), y(1.35));
    assert!(bottom > top + 200, "share 1 at y {top}, share 0 at y {bottom}: the curve falls");
    for t in [0.05, 0.3, 0.7, 0.95] {
        assert!(y(t).abs_diff(top) <= 2, "every run above {t}");
    }
    for t in [1.23, 1.3, 1.4] {
        assert!(y(t).abs_diff(bottom) <= 2, "no run above {t}");
    }
    let middle = y(1.1);
    assert!(middle > top + 60 && middle + 60 < bottom, "half the runs above 1.1: y {middle}");
    // Where it leaves the top and reaches the bottom, in threshold units: 1.0 and 1.2.
    let unit = |x: u32| x0 + f64::from(x - left) / f64::from(right - left) * (x1 - x0);
    let falls = (left..=right).find(|&x| curve[x as usize].is_some_and(|y| y > top + 3)).unwrap();
    let lands = (left..=right).find(|&x| curve[x as usize].is_some_and(|y| y + 3 >= bottom)).unwrap();
    assert!((unit(falls) - 1.0).abs() < 0.02, "leaves every run at {}", unit(falls));
    assert!((unit(lands) - 1.2).abs() < 0.02, "reaches none at {}", unit(lands));
    // The ceiling's line, above the legend: one column at 1.3.
    let lines: Vec<u32> = (0..w).filter(|&x| (0..h / 2).any(|y| red(at(x, y)))).collect();
    assert!(!lines.is_empty() && lines.len() <= 4, "one vertical red line: {lines:?}");
    assert!((unit(lines[0]) - 1.3).abs() < 0.01, "the ceiling at {}", unit(lines[0]));
}
