//! The firmware ELF: marker symbol addresses and section sizes (a minimal
//! reader: 32-bit little-endian, section headers and the symbol table).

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
    let b = std::fs::read(path).map_err(|cause| ElfError::Read { path: path.to_path_buf(), cause })?;
    let bad = || ElfError::NotElf(path.to_path_buf());
    if b.get(..6) != Some(&[0x7F, b'E', b'L', b'F', 1, 1][..]) {
        return Err(bad());
    }
    let u16_at = |o: usize| b.get(o..o + 2).map(|s| u16::from_le_bytes([s[0], s[1]]));
    let u32_at = |o: usize| b.get(o..o + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]));
    let shoff = u32_at(0x20).ok_or_else(bad)? as usize;
    let shentsize = usize::from(u16_at(0x2E).ok_or_else(bad)?);
    let shnum = usize::from(u16_at(0x30).ok_or_else(bad)?);
    struct Sh {
        kind: u32,
        flags: u32,
        offset: usize,
        size: usize,
        link: usize,
    }
    let mut sections = Vec::with_capacity(shnum);
    for i in 0..shnum {
        let o = shoff + i * shentsize;
        sections.push(Sh {
            kind: u32_at(o + 4).ok_or_else(bad)?,
            flags: u32_at(o + 8).ok_or_else(bad)?,
            offset: u32_at(o + 16).ok_or_else(bad)? as usize,
            size: u32_at(o + 20).ok_or_else(bad)? as usize,
            link: u32_at(o + 24).ok_or_else(bad)? as usize,
        });
    }
    const SHT_SYMTAB: u32 = 2;
    const SHT_NOBITS: u32 = 8;
    const SHF_WRITE: u32 = 1;
    const SHF_ALLOC: u32 = 2;
    let (mut text, mut data, mut bss) = (0u64, 0u64, 0u64);
    let mut symbols = Vec::new();
    for s in &sections {
        if s.flags & SHF_ALLOC != 0 {
            let size = s.size as u64;
            match (s.kind == SHT_NOBITS, s.flags & SHF_WRITE != 0) {
                (true, _) => bss += size,
                (false, true) => data += size,
                (false, false) => text += size,
            }
        }
        if s.kind == SHT_SYMTAB {
            let strtab = sections.get(s.link).ok_or_else(bad)?;
            let strings = b.get(strtab.offset..strtab.offset + strtab.size).ok_or_else(bad)?;
            for k in 0..s.size / 16 {
                let o = s.offset + k * 16;
                let name_at = u32_at(o).ok_or_else(bad)? as usize;
                let value = u32_at(o + 4).ok_or_else(bad)?;
                let name = strings.get(name_at..).and_then(|t| t.split(|&c| c == 0).next()).unwrap_or(&[]);
                if !name.is_empty() {
                    symbols.push((String::from_utf8_lossy(name).into_owned(), value));
                }
            }
        }
    }
    Ok(Elf { symbols, text, data, bss })
}

impl Elf {
    /// The address of symbol `name` (Thumb bit cleared).
    pub fn symbol(&self, name: &str) -> Option<u32> {
        self.symbols.iter().find(|(n, _)| n == name).map(|&(_, v)| v & !1)
    }
}
