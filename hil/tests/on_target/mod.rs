//! What the processor-in-the-loop tests share: `peristalsis pil` as a command, its JSON, and the
//! check that QEMU and a firmware are here (skipped without them, unless
//! `PERISTALSIS_REQUIRE_TOOLS=1`, set by `.ci/run`, where a missing tool fails).

use assert_cmd::Command;
use serde_json::Value;
use std::path::PathBuf;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// `peristalsis pil ARGS`.
pub fn pil(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("peristalsis").unwrap().arg("pil").args(args).output().unwrap()
}

pub fn json(out: &std::process::Output) -> Value {
    assert!(out.status.success(), "pil failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Whether the firmware `name` (thumbv7m) and QEMU are here; see the module doc.
pub fn firmware_or_skip(name: &str) -> bool {
    let elf = root().join("target/embedded/thumbv7m-none-eabi/release").join(name);
    let qemu = std::process::Command::new("qemu-system-arm").arg("--version").output().is_ok();
    let missing = match (elf.exists(), qemu) {
        (true, true) => return true,
        (false, _) => format!("{} missing: run bash scripts/firmware-check.sh", elf.display()),
        (true, false) => "qemu-system-arm not found: run bash scripts/firmware-setup.sh".to_string(),
    };
    let required = std::env::var("PERISTALSIS_REQUIRE_TOOLS").is_ok_and(|v| v == "1");
    assert!(!required, "{missing} (PERISTALSIS_REQUIRE_TOOLS=1)");
    eprintln!("SKIPPED: {missing}");
    false
}
