//! Picks the memory layout (`memory.x` for cortex-m-rt's `link.x`) and the Q-table the greedy
//! build compiles in.
//!
//! Memory, first that applies: `$PERISTALSIS_MEMORY_X` (your board's `memory.x`), the feature
//! `board-stm32f4` (`memory/stm32f4.x`, flash at 0x0800_0000; thumbv7em targets only), else the
//! QEMU board of the target (`memory/{lm3s6965,microbit,mps2-an386}.x`, flash at 0).
//!
//! Table: `$PERISTALSIS_Q_TABLE` (a `q_table.rs` written by `peristalsis train`, or the
//! directory holding it), else `table/q_table.rs` (the project's reference table).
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

fn main() {
    let target = env::var("TARGET").unwrap_or_default();
    let out = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR"));
    let memory = memory_x(&target).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    fs::copy(&memory, out.join("memory.x")).unwrap_or_else(|e| panic!("{}: {e}", memory.display()));
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed={}", memory.display());

    println!("cargo:rerun-if-env-changed=PERISTALSIS_Q_TABLE");
    let mut table = env::var("PERISTALSIS_Q_TABLE")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from("table/q_table.rs"));
    if table.is_dir() {
        table = table.join("q_table.rs");
    }
    if table.extension().is_some_and(|e| e == "json") {
        table.set_extension("rs");
    }
    let source = fs::read_to_string(&table).unwrap_or_else(|e| {
        panic!("PERISTALSIS_Q_TABLE: {}: {e} (a q_table.rs from `peristalsis train`)", table.display())
    });
    fs::write(out.join("q_table.rs"), source).expect("q_table.rs");
    println!("cargo:rerun-if-changed={}", table.display());
    println!("cargo:rerun-if-changed=build.rs");
}
