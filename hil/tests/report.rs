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

#[test]
fn a_busy_or_bad_out_fails_before_any_sweep() {
    let dir = tempfile::tempdir().unwrap();
    // This test process is alive: its pid holds the lock.
    std::fs::write(dir.path().join(".peristalsis.lock"), format!("pid {}\n", std::process::id())).unwrap();
    let report = |out: &std::path::Path| {
        let clock = std::time::Instant::now();
        let out =
            Command::cargo_bin("peristalsis").unwrap().args(["report", "--out"]).arg(out).output().unwrap();
        (out, clock.elapsed().as_secs())
    };
    // The full report takes minutes: the error must come first.
    let (busy, seconds) = report(dir.path());
    let err = String::from_utf8_lossy(&busy.stderr);
    assert!(!busy.status.success() && seconds < 20, "{seconds} s: {err}");
    assert!(
        err.contains("in use by another run") && err.contains(&format!("pid {}", std::process::id())),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "nothing written while locked");
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let (bad, seconds) = report(&file.join("sub"));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && seconds < 20 && err.contains("a-file"), "{seconds} s: {err}");
}
