//! Picks the memory layout of the QEMU board for the target, and the Q-table the greedy build
//! compiles in: `$PERISTALSIS_Q_TABLE` (a `q_table.rs` written by `peristalsis train`, or the
//! directory holding it), else `table/q_table.rs` (the project's reference table).
use std::{env, fs, path::PathBuf};

fn main() {
    let target = env::var("TARGET").unwrap_or_default();
    let board = if target.starts_with("thumbv6m") {
        "microbit"
    } else if target.starts_with("thumbv7em") {
        "mps2-an386"
    } else {
        "lm3s6965"
    };
    let out = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR"));
    let memory = format!("memory/{board}.x");
    fs::copy(&memory, out.join("memory.x")).expect("memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed={memory}");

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
