//! The zip container of an archive: the end-of-central-directory record (zip64 records
//! understood), the central directory's entries, and each member's bytes, stored or
//! inflated up to the size its entry declares, with their CRC.

use super::{err, le, npy, NpzError};
use crate::transitions_file::clip;
use crc::{Crc, CRC_32_ISO_HDLC};
use std::io::Read;

static CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// Little-endian field of `n <= 8` bytes at `at`, or an error naming `what`.
fn field(bytes: &[u8], at: usize, n: usize, what: &str) -> Result<u64, NpzError> {
    match le(bytes, at, n) {
        Some(v) => Ok(v),
        None => err(format!("not a zip archive: the {what} runs past the end")),
    }
}

fn to_usize(v: u64, what: &str) -> Result<usize, NpzError> {
    usize::try_from(v).or_else(|_| err(format!("the {what} does not fit in memory")))
}

/// Where the central directory is and how many entries it has.
pub(super) struct Directory {
    /// Where its first entry starts.
    pub(super) offset: usize,
    /// How many entries it has.
    pub(super) entries: u64,
}

impl Directory {
    /// Finds the end-of-central-directory record (the last one, after at most a 64 KiB
    /// comment) and, where its fields are saturated, the zip64 record it points to.
    pub(super) fn find(bytes: &[u8]) -> Result<Self, NpzError> {
        const EOCD: u64 = 0x0605_4b50;
        let lowest = bytes.len().saturating_sub(22 + 0xffff);
        let Some(eocd) = (lowest..bytes.len().saturating_sub(21))
            .rev()
            .find(|&i| field(bytes, i, 4, "record").ok() == Some(EOCD))
        else {
            return err("not a zip archive (no end of central directory): is it an .npz file?");
        };
        let entries = field(bytes, eocd + 10, 2, "directory")?;
        let offset = field(bytes, eocd + 16, 4, "directory")?;
        if entries != 0xffff && offset != 0xffff_ffff {
            let offset = to_usize(offset, "directory")?;
            return Ok(Directory { offset, entries });
        }
        // Zip64: the locator sits right before the record and points to the zip64 record.
        let locator = eocd
            .checked_sub(20)
            .filter(|&l| field(bytes, l, 4, "locator").ok() == Some(0x0706_4b50));
        let Some(locator) = locator else {
            return err("a zip64 archive without its zip64 locator");
        };
        let record = to_usize(field(bytes, locator + 8, 8, "locator")?, "zip64 record")?;
        if field(bytes, record, 4, "zip64 record")? != 0x0606_4b50 {
            return err("the zip64 locator does not point to a zip64 record");
        }
        let entries = field(bytes, record + 32, 8, "zip64 record")?;
        let offset = to_usize(field(bytes, record + 48, 8, "zip64 record")?, "directory")?;
        Ok(Directory { offset, entries })
    }
}

/// One central-directory entry.
pub(super) struct Entry {
    name: String,
    method: u64,
    crc: u32,
    compressed: usize,
    /// Its size uncompressed, as the entry declares it.
    pub(super) size: usize,
    local: usize,
}

impl Entry {
    /// Reads the entry at `*at` and moves `*at` past it.
    pub(super) fn read(bytes: &[u8], at: &mut usize) -> Result<Self, NpzError> {
        let p = *at;
        if field(bytes, p, 4, "directory")? != 0x0201_4b50 {
            return err("the central directory is damaged (bad entry signature)");
        }
        let flags = field(bytes, p + 8, 2, "entry")?;
        let method = field(bytes, p + 10, 2, "entry")?;
        let crc = field(bytes, p + 16, 4, "entry")? as u32;
        let mut compressed = field(bytes, p + 20, 4, "entry")?;
        let mut size = field(bytes, p + 24, 4, "entry")?;
        let name_len = field(bytes, p + 28, 2, "entry")? as usize;
        let extra_len = field(bytes, p + 30, 2, "entry")? as usize;
        let comment_len = field(bytes, p + 32, 2, "entry")? as usize;
        let mut local = field(bytes, p + 42, 4, "entry")?;
        let name_at = p + 46;
        let name = bytes
            .get(name_at..name_at + name_len)
            .ok_or_else(|| NpzError("an entry's name runs past the end".into()))?;
        let name = String::from_utf8_lossy(name).into_owned();
        // The zip64 extra field holds, in this order, whichever of the three is saturated.
        let mut x = name_at + name_len;
        let extra_end = x + extra_len;
        while x + 4 <= extra_end {
            let (id, len) = (
                field(bytes, x, 2, "extra")?,
                field(bytes, x + 2, 2, "extra")?,
            );
            if id == 1 {
                let mut y = x + 4;
                for v in [&mut size, &mut compressed, &mut local] {
                    if *v == 0xffff_ffff {
                        *v = field(bytes, y, 8, "zip64 extra")?;
                        y += 8;
                    }
                }
            }
            x += 4 + len as usize;
        }
        *at = extra_end + comment_len;
        if flags & 1 != 0 {
            return err(format!("{} is encrypted", clip(&name)));
        }
        Ok(Entry {
            name,
            method,
            crc,
            compressed: to_usize(compressed, "entry")?,
            size: to_usize(size, "entry")?,
            local: to_usize(local, "entry")?,
        })
    }

    /// The entry's name without `.npy` (`observations`).
    pub(super) fn array_name(&self) -> &str {
        self.name.strip_suffix(".npy").unwrap_or(&self.name)
    }

    /// The entry's array, its shape and values: inflated while it is read, only up to the
    /// size the entry declares, which must be what its `.npy` header needs; at most `budget`
    /// values (taken from it). CRC checked.
    pub(super) fn array(
        &self,
        bytes: &[u8],
        budget: &mut usize,
    ) -> Result<(Vec<usize>, Vec<f64>), String> {
        let e = |e: NpzError| e.0;
        if field(bytes, self.local, 4, "local header").map_err(e)? != 0x0403_4b50 {
            return Err("the local header is damaged".into());
        }
        let skip = field(bytes, self.local + 26, 2, "local header").map_err(e)?
            + field(bytes, self.local + 28, 2, "local header").map_err(e)?;
        let start = self.local + 30 + skip as usize;
        let raw = start
            .checked_add(self.compressed)
            .and_then(|end| bytes.get(start..end))
            .ok_or("the data run past the end (truncated?)")?;
        let stream: Box<dyn Read + '_> = match self.method {
            0 if self.compressed == self.size => Box::new(raw),
            0 => {
                return Err(format!(
                    "stored in {} bytes, the directory says {}",
                    self.compressed, self.size
                ))
            }
            8 => Box::new(flate2::read::DeflateDecoder::new(raw)),
            m => return Err(format!("compression method {m} is not supported")),
        };
        let mut member = Member {
            inner: stream.take(self.size as u64 + 1),
            digest: CRC32.digest(),
            size: self.size,
        };
        let array = npy::read(|buf| member.fill(buf), self.size, budget)?;
        let mut extra = [0u8; 1];
        if member.fill(&mut extra).is_ok() {
            return Err(format!(
                "inflates to more than the {} bytes its directory entry declares",
                self.size
            ));
        }
        if member.digest.finalize() != self.crc {
            return Err("bad CRC (the archive is damaged)".into());
        }
        Ok(array)
    }
}

/// A member's bytes as they are inflated, at most its declared size and one byte, with
/// their CRC.
struct Member<'r> {
    inner: std::io::Take<Box<dyn Read + 'r>>,
    digest: crc::Digest<'static, u32>,
    size: usize,
}

impl Member<'_> {
    /// Fills `buf`, or says why not: the data end early, or do not inflate.
    fn fill(&mut self, buf: &mut [u8]) -> Result<(), String> {
        let mut at = 0;
        while at < buf.len() {
            match self.inner.read(&mut buf[at..]) {
                Ok(0) => {
                    return Err(format!(
                        "the data end before the {} bytes the directory says (truncated?)",
                        self.size
                    ))
                }
                Ok(n) => {
                    self.digest.update(&buf[at..at + n]);
                    at += n;
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(format!("cannot inflate: {e}")),
            }
        }
        Ok(())
    }
}
