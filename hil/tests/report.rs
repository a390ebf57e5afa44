//! `peristalsis report --quick` writes the report, its plots and their data.

use assert_cmd::Command;

#[test]
fn the_quick_report_writes_markdown_svg_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("peristalsis")
        .unwrap()
        .args(["report", "--quick", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("report.md"), "{stdout}");
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    for section in [
        "## Error against run time: the plant's integrators",
        "## Error against run time: the controller's number formats",
        "## Stability: the step check",
        "### Stiff and extreme scenes",
        "## Terms a scene does not need",
    ] {
        assert!(md.contains(section), "missing {section}");
    }
    for file in [
        "numerics-work-precision-default.svg",
        "numerics-work-precision-stiff-tethers.svg",
        "numerics-work-precision-stiff-contact-3e3.svg",
        "numerics-work-precision-stiff-contact.svg",
        "numerics-work-precision.csv",
        "numerics-formats.svg",
        "numerics-formats.csv",
        "numerics-critical-step.svg",
        "numerics-critical-step.csv",
        "numerics-extreme.csv",
        "numerics-cost.csv",
    ] {
        let text = std::fs::read_to_string(dir.path().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(text.len() > 100, "{file} is nearly empty");
        assert!(md.contains(file), "report.md does not link {file}");
        assert!(!text.contains("NaN"), "{file} holds a NaN");
    }
    // No extreme case ends in a non-finite number: each is stable, refused or stopped.
    let extreme = std::fs::read_to_string(dir.path().join("numerics-extreme.csv")).unwrap();
    for line in extreme.lines().skip(1) {
        assert!(["stable", "refused", "stopped"].iter().any(|k| line.contains(&format!(",{k},"))), "{line}");
    }
}
