//! Picks the memory layout (`memory.x` for cortex-m-rt's `link.x`), the Q-tables the greedy
//! builds compile in and the local builds' ring capacity.
//!
//! Memory, first that applies: `$PERISTALSIS_MEMORY_X` (your board's `memory.x`), the feature
//! `board-stm32f4` (`memory/stm32f4.x`, flash at 0x0800_0000; thumbv7em targets only), else the
//! QEMU board of the target (`memory/{lm3s6965,microbit,mps2-an386}.x`, flash at 0).
//!
//! Tables: fw-greedy's `$PERISTALSIS_Q_TABLE` (a central `q_table.rs` written by `peristalsis
//! train`, or the directory holding it), else `table/q_table.rs` (the project's reference table);
//! fw-greedy-local's `$PERISTALSIS_NODE_TABLE` (a local one), else `table/local/q_table.rs`.
//!
//! Capacity: the local builds hold tubes of up to `$PERISTALSIS_RINGS` rings (5 ..= 1024, default 128).
use std::{env, fs, path::PathBuf};

/// The `memory.x` to link with, or why the build cannot have one.
fn memory_x(target: &str) -> Result<PathBuf, String> {
    println!("cargo:rerun-if-env-changed=PERISTALSIS_MEMORY_X");
    if let Ok(path) = env::var("PERISTALSIS_MEMORY_X") {
        let path = PathBuf::from(path);
        return if path.is_file() {
            Ok(path)
        } else {
            Err(format!(
                "PERISTALSIS_MEMORY_X={}: no such file (a memory.x with FLASH and RAM)",
                path.display()
            ))
        };
    }
    if env::var_os("CARGO_FEATURE_BOARD_STM32F4").is_some() {
        return if target.starts_with("thumbv7em") {
            Ok(PathBuf::from("memory/stm32f4.x"))
        } else {
            Err(format!(
                "feature board-stm32f4 (Cortex-M4F) needs --target thumbv7em-none-eabihf, not {target}"
            ))
        };
    }
    let board = if target.starts_with("thumbv6m") {
        "microbit"
    } else if target.starts_with("thumbv7em") {
        "mps2-an386"
    } else {
        "lm3s6965"
    };
    Ok(PathBuf::from(format!("memory/{board}.x")))
}

/// The local builds' ring capacity unless `PERISTALSIS_RINGS` says otherwise: past the paper's
/// tube and the 100-ring long tube, within 8 KB of RAM for the local learner.
const DEFAULT_RINGS: usize = 128;

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1)
}

/// Copies the table `$var` names (a `q_table.rs` written by `peristalsis train`, the directory
/// holding it, or its `q_table.json` beside it), else `default`, to `OUT_DIR/name`; a central
/// table where a local one belongs (or the reverse) is refused by name.
fn copy_table(out: &std::path::Path, var: &str, default: &str, name: &str, local: bool) {
    println!("cargo:rerun-if-env-changed={var}");
    let mut table = env::var(var).map(PathBuf::from).unwrap_or_else(|_| PathBuf::from(default));
    if table.is_dir() {
        table = table.join("q_table.rs");
    }
    if table.extension().is_some_and(|e| e == "json") {
        table.set_extension("rs");
    }
    let source = fs::read_to_string(&table).unwrap_or_else(|e| {
        fail(&format!("{var}: {}: {e} (a q_table.rs from `peristalsis train`)", table.display()))
    });
    let is_local = source.contains("pub const fn nodes()");
    if is_local != local {
        let (want, got) = if local { ("local", "central") } else { ("central", "local") };
        fail(&format!("{var}: {} is a {got} table; this build takes a {want} one", table.display()));
    }
    fs::write(out.join(name), source).expect(name);
    println!("cargo:rerun-if-changed={}", table.display());
}

fn main() {
    let target = env::var("TARGET").unwrap_or_default();
    let out = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR"));
    let memory = memory_x(&target).unwrap_or_else(|e| fail(&e));
    fs::copy(&memory, out.join("memory.x")).unwrap_or_else(|e| panic!("{}: {e}", memory.display()));
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed={}", memory.display());

    copy_table(&out, "PERISTALSIS_Q_TABLE", "table/q_table.rs", "q_table.rs", false);
    copy_table(&out, "PERISTALSIS_NODE_TABLE", "table/local/q_table.rs", "q_nodes.rs", true);

    println!("cargo:rerun-if-env-changed=PERISTALSIS_RINGS");
    let rings = match env::var("PERISTALSIS_RINGS") {
        Err(_) => DEFAULT_RINGS,
        Ok(text) => match text.parse::<usize>() {
            Ok(n) if (5..=1024).contains(&n) => n,
            _ => fail(&format!("PERISTALSIS_RINGS={text}: the tube length a local build holds, 5 ..= 1024")),
        },
    };
    let capacity = format!(
        "/// Rings of the longest tube the local builds run (`PERISTALSIS_RINGS`, default {DEFAULT_RINGS}).\npub const RINGS: usize = {rings};\n"
    );
    fs::write(out.join("capacity.rs"), capacity).expect("capacity.rs");
    println!("cargo:rerun-if-changed=build.rs");
}
