//! The firmware ELF: marker symbol addresses and section sizes, read with
//! the `object` crate (32-bit little-endian ELF, as Cortex-M firmware is).

use object::elf::{SHF_ALLOC, SHF_WRITE, SHT_NOBITS};
use object::read::elf::{ElfFile32, SectionHeader};
use object::{LittleEndian, Object, ObjectSymbol};
use std::path::{Path, PathBuf};

/// Why an ELF could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ElfError {
    /// The file cannot be read.
    #[error("firmware {}: {cause}", path.display())]
    Read {
        /// The ELF.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// Not a 32-bit little-endian ELF, or truncated.
    #[error("firmware {}: not a 32-bit little-endian ELF (a Cortex-M firmware)", .0.display())]
    NotElf(PathBuf),
}

/// What `pil` needs of a firmware ELF.
pub struct Elf {
    symbols: Vec<(String, u32)>,
    /// text bytes (vector table, code, read-only data).
    pub text: u64,
    /// data bytes (initialised RAM).
    pub data: u64,
    /// bss bytes (zeroed RAM).
    pub bss: u64,
}

/// Reads the section sizes and the symbols of the ELF at `path`.
pub fn read_elf(path: &Path) -> Result<Elf, ElfError> {
    // The firmware images are tens of kilobytes (with debug info a few MiB).
    let bytes = plant::capped::read(path, 64 << 20)
        .map_err(|cause| ElfError::Read { path: path.to_path_buf(), cause: cause.into() })?;
    parse(&bytes).ok_or_else(|| ElfError::NotElf(path.to_path_buf()))
}

/// The sizes and symbols of the ELF in `bytes`; `None` if it is not a
/// (whole) 32-bit little-endian ELF.
fn parse(bytes: &[u8]) -> Option<Elf> {
    let file = ElfFile32::<LittleEndian>::parse(bytes).ok()?;
    let endian = file.endian();
    let (mut text, mut data, mut bss) = (0u64, 0u64, 0u64);
    for header in file.elf_section_table().iter() {
        let flags = header.sh_flags(endian);
        if !flags.contains(SHF_ALLOC) {
            continue;
        }
        let size = u64::from(header.sh_size(endian));
        match (header.sh_type(endian) == SHT_NOBITS, flags.contains(SHF_WRITE)) {
            (true, _) => bss += size,
            (false, true) => data += size,
            (false, false) => text += size,
        }
    }
    let mut symbols = Vec::new();
    for symbol in file.symbols() {
        let name = symbol.name().ok()?;
        if !name.is_empty() {
            symbols.push((name.to_owned(), u32::try_from(symbol.address()).ok()?));
        }
    }
    Some(Elf { symbols, text, data, bss })
}

impl Elf {
    /// The address of symbol `name` (Thumb bit cleared).
    pub fn symbol(&self, name: &str) -> Option<u32> {
        self.symbols.iter().find(|(n, _)| n == name).map(|&(_, v)| v & !1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The firmware ELFs built here (by `scripts/firmware-build.sh`), if any.
    fn firmware() -> Vec<PathBuf> {
        let embedded = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/embedded");
        let mut found = Vec::new();
        for target in std::fs::read_dir(&embedded).into_iter().flatten().flatten() {
            for name in ["fw-greedy", "fw-learn"] {
                let elf = target.path().join("release").join(name);
                if elf.is_file() {
                    found.push(elf);
                }
            }
        }
        if found.is_empty() {
            eprintln!("SKIPPED: no firmware under {} (bash scripts/firmware-build.sh)", embedded.display());
        }
        found
    }

    /// The stdout of `tool args`, or `None` if the tool is not installed.
    fn run(tool: &str, args: &[&Path]) -> Option<String> {
        let out = std::process::Command::new(tool).args(args).output().ok()?;
        assert!(out.status.success(), "{tool} failed: {}", String::from_utf8_lossy(&out.stderr));
        Some(String::from_utf8_lossy(&out.stdout).into_owned())
    }

    #[test]
    fn firmware_sizes_and_markers_agree_with_binutils() {
        for elf in firmware() {
            let read = read_elf(&elf).unwrap();
            // Berkeley `size`: text, data, bss on the second line.
            if let Some(size) = run("size", &[&elf]) {
                let row: Vec<u64> = size
                    .lines()
                    .nth(1)
                    .unwrap()
                    .split_whitespace()
                    .take(3)
                    .map(|v| v.parse().unwrap())
                    .collect();
                assert_eq!(row, [read.text, read.data, read.bss], "{}", elf.display());
            }
            if let Some(nm) = run("nm", &[&elf]) {
                for marker in ["insn_mark_start", "insn_mark_stop"] {
                    let line = nm.lines().find(|l| l.ends_with(&format!(" {marker}"))).unwrap();
                    let address = u32::from_str_radix(line.split(' ').next().unwrap(), 16).unwrap();
                    assert_eq!(read.symbol(marker), Some(address & !1), "{marker} in {}", elf.display());
                }
            }
            assert!(read.text > 1000, "{}: text {}", elf.display(), read.text);
            assert_eq!(read.symbol("no_such_symbol"), None);
        }
    }

    #[test]
    fn truncated_firmware_is_not_an_elf() {
        for elf in firmware() {
            let bytes = std::fs::read(&elf).unwrap();
            for len in [0, 4, 52, bytes.len() / 2] {
                assert!(parse(&bytes[..len]).is_none(), "{} cut at {len}", elf.display());
            }
        }
    }

    #[test]
    fn other_files_are_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("fw-missing");
        assert!(matches!(read_elf(&missing), Err(ElfError::Read { .. })));
        let text = dir.path().join("fw-text");
        std::fs::write(&text, "not an ELF").unwrap();
        let e = read_elf(&text).err().unwrap();
        assert!(matches!(e, ElfError::NotElf(_)) && e.to_string().contains("32-bit little-endian"), "{e}");
        // This test binary: an ELF, but 64-bit on the usual hosts.
        let host = std::env::current_exe().unwrap();
        if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
            assert!(matches!(read_elf(&host), Err(ElfError::NotElf(_))));
        }
    }
}
