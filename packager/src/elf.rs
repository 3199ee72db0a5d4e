//! What a shipped shared library asks of the machine that loads it, read from its ELF file: the
//! symbol versions it needs (`.gnu.version_r`, e.g. `GLIBC_2.14` from `libc.so.6`) and its section
//! names (to check that no `.debug_*` section is shipped). ELF64 little-endian only (x86-64 Linux).

/// The parts of an ELF shared library that decide where it loads and what it weighs.
#[derive(Clone, Debug, Default)]
pub struct ElfInfo {
    /// Names of all sections.
    pub sections: Vec<String>,
    /// Needed symbol versions: (library file, version name), e.g. (`libc.so.6`, `GLIBC_2.14`).
    pub needed_versions: Vec<(String, String)>,
}

impl ElfInfo {
    /// The highest `GLIBC_x.y` version needed (by any library file), as (x, y).
    pub fn max_glibc(&self) -> Option<(u32, u32)> {
        self.needed_versions
            .iter()
            .filter_map(|(_, v)| parse_glibc(v))
            .max()
    }

    /// The `.debug_*` (and `.zdebug_*`) sections: empty for a binary fit to ship.
    pub fn debug_sections(&self) -> Vec<&str> {
        self.sections
            .iter()
            .map(String::as_str)
            .filter(|s| s.starts_with(".debug") || s.starts_with(".zdebug"))
            .collect()
    }
}

/// `GLIBC_2.17` → (2, 17); other version names → None.
pub fn parse_glibc(version: &str) -> Option<(u32, u32)> {
    let rest = version.strip_prefix("GLIBC_")?;
    let mut it = rest.split('.');
    let major = it.next()?.parse().ok()?;
    let minor = it.next().map_or(Some(0), |m| m.parse().ok())?;
    Some((major, minor))
}

/// A bounds-checked little-endian reader over the file.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn slice(&self, off: u64, len: u64) -> Result<&[u8], String> {
        let start = usize::try_from(off).map_err(|_| "offset out of range".to_string())?;
        let len = usize::try_from(len).map_err(|_| "length out of range".to_string())?;
        start
            .checked_add(len)
            .and_then(|end| self.0.get(start..end))
            .ok_or_else(|| format!("truncated ELF file: {len} bytes at {start} past its end"))
    }
    fn u16(&self, off: u64) -> Result<u16, String> {
        let b = self.slice(off, 2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&self, off: u64) -> Result<u32, String> {
        let b = self.slice(off, 4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&self, off: u64) -> Result<u64, String> {
        let b = self.slice(off, 8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    /// The NUL-terminated string at `off`.
    fn cstr(&self, off: u64) -> Result<String, String> {
        let rest = self.slice(off, 0).map(|_| &self.0[off as usize..])?;
        let end = rest
            .iter()
            .position(|&c| c == 0)
            .ok_or("unterminated string in ELF string table")?;
        Ok(String::from_utf8_lossy(&rest[..end]).into_owned())
    }
}

/// One section header (the fields used here).
struct Section {
    name: u32,
    kind: u32,
    offset: u64,
    size: u64,
    link: u32,
    info: u32,
}

const SHT_GNU_VERNEED: u32 = 0x6fff_fffe;

/// Read the section names and needed symbol versions of an ELF64 little-endian file.
pub fn inspect(file: &[u8]) -> Result<ElfInfo, String> {
    let b = Bytes(file);
    if b.slice(0, 6)? != b"\x7fELF\x02\x01" {
        return Err("not an ELF64 little-endian file".into());
    }
    let shoff = b.u64(0x28)?;
    let shentsize = u64::from(b.u16(0x3a)?);
    let shnum = u64::from(b.u16(0x3c)?);
    let shstrndx = u64::from(b.u16(0x3e)?);
    if shentsize < 64 {
        return Err(format!("section header size {shentsize} < 64"));
    }
    let sections = (0..shnum)
        .map(|i| {
            let h = shoff + i * shentsize;
            Ok(Section {
                name: b.u32(h)?,
                kind: b.u32(h + 4)?,
                offset: b.u64(h + 24)?,
                size: b.u64(h + 32)?,
                link: b.u32(h + 40)?,
                info: b.u32(h + 44)?,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let section = |i: u64| {
        sections
            .get(i as usize)
            .ok_or_else(|| format!("section index {i} out of range"))
    };
    let names = section(shstrndx)?;
    let mut info = ElfInfo::default();
    for s in &sections {
        info.sections
            .push(b.cstr(names.offset + u64::from(s.name))?);
    }
    for s in sections.iter().filter(|s| s.kind == SHT_GNU_VERNEED) {
        let strtab = section(u64::from(s.link))?.offset;
        b.slice(s.offset, s.size)?;
        let mut need = s.offset;
        for _ in 0..s.info {
            let count = b.u16(need + 2)?;
            let file = b.cstr(strtab + u64::from(b.u32(need + 4)?))?;
            let mut aux = need + u64::from(b.u32(need + 8)?);
            for _ in 0..count {
                let name = b.cstr(strtab + u64::from(b.u32(aux + 8)?))?;
                info.needed_versions.push((file.clone(), name));
                aux += u64::from(b.u32(aux + 12)?);
            }
            let next = b.u32(need + 12)?;
            if next == 0 {
                break;
            }
            need += u64::from(next);
        }
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glibc_version_names() {
        assert_eq!(parse_glibc("GLIBC_2.17"), Some((2, 17)));
        assert_eq!(parse_glibc("GLIBC_2.2.5"), Some((2, 2)));
        assert_eq!(parse_glibc("GLIBC_2"), Some((2, 0)));
        assert_eq!(parse_glibc("GLIBC_PRIVATE"), None);
        assert_eq!(parse_glibc("GCC_3.0"), None);
        assert!(parse_glibc("GLIBC_2.34") > parse_glibc("GLIBC_2.4"));
    }

    #[test]
    fn reads_the_running_test_binary() {
        // The test executable is an ELF file linked against the host's libc.
        let exe = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        let info = inspect(&exe).expect("parses");
        assert!(info.sections.iter().any(|s| s == ".text"));
        assert!(info.sections.iter().any(|s| s == ".gnu.version_r"));
        assert!(info
            .needed_versions
            .iter()
            .any(|(f, _)| f.starts_with("libc.so")));
        assert!(info.max_glibc().is_some_and(|v| v >= (2, 2)));
    }

    #[test]
    fn refuses_what_is_not_elf64() {
        assert!(inspect(b"").is_err());
        assert!(inspect(b"\x7fELF\x01\x01 not 64-bit").is_err());
        let mut truncated = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        truncated.truncate(100);
        assert!(inspect(&truncated).is_err());
    }
}
