//! numpy `.npz` archives, as `np.savez` and `np.savez_compressed` write them: a zip file
//! (entries stored or deflated, zip64 records understood) of `.npy` arrays. [`parse`] turns
//! the bytes into named arrays of `f64` in C order, checking the zip structure, every CRC and
//! every `.npy` header; it never trusts a length it has not checked against the bytes.
//!
//! Supported `.npy` element types: little- or big-endian floats (`f2` excluded: `f4`, `f8`),
//! signed and unsigned integers of 1-8 bytes, and `b1` (bool). Object arrays (`O`, pickles)
//! are refused: they cannot be read without running Python.
//!
//! What is read is bounded, so that a small archive cannot make `lawer fit` inflate or hold
//! more than it can use (a "zip bomb"): an archive file is at most [`MAX_ARCHIVE_BYTES`], its
//! members declare at most [`MAX_DATA_BYTES`] uncompressed together (checked in the central
//! directory, before anything is inflated), its arrays hold at most [`MAX_VALUES`] values
//! together (checked in each `.npy` header, before its data are inflated), and a member is
//! inflated only up to the size its directory entry declares, which must be exactly what its
//! `.npy` header's shape and element type need: one byte more and it is refused. The
//! arrays then take at most 8 bytes a value (256 MiB), the archive its own size.

pub mod transitions;

use crate::transitions_file::clip;
use crc::{Crc, CRC_32_ISO_HDLC};
use std::fmt;
use std::io::Read;

/// The most the members of one archive may declare uncompressed, all together: 256 MiB, as
/// many bytes as [`MAX_VALUES`] values of `f8`.
pub const MAX_DATA_BYTES: u64 = 256 << 20;

/// The most values the arrays of one archive may hold, all together: 2^25 (33.5 million,
/// 256 MiB as `f64`), about 2 million transitions of the widest task (6 state, 3 action
/// dims: 17 values a transition) and 4.8 million of the pendulum's (7), more than a fit
/// uses.
pub const MAX_VALUES: usize = 1 << 25;

/// The largest archive file read: [`MAX_DATA_BYTES`] and 1 MiB for the zip headers, the
/// directory and what deflate adds to incompressible data.
pub const MAX_ARCHIVE_BYTES: u64 = MAX_DATA_BYTES + (1 << 20);

/// The longest `.npy` header read (numpy writes about 128 bytes, and itself refuses more
/// than 10 000 unless told otherwise).
pub const MAX_NPY_HEADER: usize = 1 << 16;

static CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// `reader` stopped with an error once it has given more than [`MAX_ARCHIVE_BYTES`]: what
/// an archive is read through before [`parse`] (a stream or a device is never read whole).
pub fn bounded<R: Read>(reader: R) -> impl Read {
    Bounded {
        inner: reader.take(MAX_ARCHIVE_BYTES + 1),
        given: 0,
    }
}

struct Bounded<R> {
    inner: std::io::Take<R>,
    given: u64,
}

impl<R: Read> Read for Bounded<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.given += n as u64;
        if self.given > MAX_ARCHIVE_BYTES {
            return Err(std::io::Error::other(too_large()));
        }
        Ok(n)
    }
}

/// Why an archive over [`MAX_ARCHIVE_BYTES`] is refused.
pub fn too_large() -> String {
    format!(
        "an .npz archive of more than {} MiB, the most lawer reads of one",
        MAX_ARCHIVE_BYTES >> 20
    )
}

/// Why an archive cannot be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NpzError(pub String);

impl fmt::Display for NpzError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NpzError {}

fn err<T>(message: impl Into<String>) -> Result<T, NpzError> {
    Err(NpzError(message.into()))
}

/// One array of an archive.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// The entry's name without `.npy` (`observations`).
    pub name: String,
    /// Its shape (empty for a scalar).
    pub shape: Vec<usize>,
    /// Its values in C (row-major) order, converted to `f64` (bool: 0 or 1).
    pub data: Vec<f64>,
}

/// The arrays of an `.npz` archive, in the order of its central directory (bounded as the
/// [module](self) says).
pub fn parse(bytes: &[u8]) -> Result<Vec<Array>, NpzError> {
    if bytes.len() as u64 > MAX_ARCHIVE_BYTES {
        return err(too_large());
    }
    let directory = Directory::find(bytes)?;
    let mut entries = Vec::new();
    let mut at = directory.offset;
    let mut declared = 0u64;
    for _ in 0..directory.entries {
        let entry = Entry::read(bytes, &mut at)?;
        declared = declared.saturating_add(entry.size as u64);
        if declared > MAX_DATA_BYTES {
            return err(format!(
                "{}: the archive's members declare more than {} MiB uncompressed, the most lawer reads of one",
                clip(entry.array_name()),
                MAX_DATA_BYTES >> 20
            ));
        }
        entries.push(entry);
    }
    let mut budget = MAX_VALUES;
    let mut arrays = Vec::with_capacity(entries.len());
    for entry in &entries {
        let name = entry.array_name();
        let (shape, data) = entry
            .array(bytes, &mut budget)
            .map_err(|e| NpzError(format!("{}: {e}", clip(name))))?;
        arrays.push(Array {
            name: name.to_string(),
            shape,
            data,
        });
    }
    Ok(arrays)
}

/// Little-endian field of `n <= 8` bytes at `at`, or an error naming `what`.
fn field(bytes: &[u8], at: usize, n: usize, what: &str) -> Result<u64, NpzError> {
    let end = at.checked_add(n).filter(|&e| e <= bytes.len());
    match end.and_then(|e| bytes.get(at..e)) {
        Some(b) => Ok(b.iter().rev().fold(0u64, |v, &x| (v << 8) | u64::from(x))),
        None => err(format!("not a zip archive: the {what} runs past the end")),
    }
}

fn to_usize(v: u64, what: &str) -> Result<usize, NpzError> {
    usize::try_from(v).or_else(|_| err(format!("the {what} does not fit in memory")))
}

/// Where the central directory is and how many entries it has.
struct Directory {
    offset: usize,
    entries: u64,
}

impl Directory {
    /// Finds the end-of-central-directory record (the last one, after at most a 64 KiB
    /// comment) and, where its fields are saturated, the zip64 record it points to.
    fn find(bytes: &[u8]) -> Result<Self, NpzError> {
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
struct Entry {
    name: String,
    method: u64,
    crc: u32,
    compressed: usize,
    size: usize,
    local: usize,
}

impl Entry {
    /// Reads the entry at `*at` and moves `*at` past it.
    fn read(bytes: &[u8], at: &mut usize) -> Result<Self, NpzError> {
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
    fn array_name(&self) -> &str {
        self.name.strip_suffix(".npy").unwrap_or(&self.name)
    }

    /// The entry's array, its shape and values: inflated while it is read, only up to the
    /// size the entry declares, which must be what its `.npy` header needs; at most `budget`
    /// values (taken from it). CRC checked.
    fn array(&self, bytes: &[u8], budget: &mut usize) -> Result<(Vec<usize>, Vec<f64>), String> {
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
        let array = npy(&mut member, self.size, budget)?;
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

/// An `.npy` file of `size` bytes read from `r`: its shape and values (C order). The header
/// is read first and must account for exactly `size` bytes and at most `budget` values.
fn npy(
    r: &mut Member<'_>,
    size: usize,
    budget: &mut usize,
) -> Result<(Vec<usize>, Vec<f64>), String> {
    let mut start = vec![0u8; size.min(12)];
    r.fill(&mut start)?;
    if start.get(..6) != Some(b"\x93NUMPY".as_slice()) {
        return Err("not an .npy array (bad magic)".into());
    }
    let major = *start.get(6).ok_or("truncated header")?;
    let (len, at) = match major {
        1 => (
            field(&start, 8, 2, "header").map_err(|_| "truncated header")? as usize,
            10,
        ),
        2 | 3 => (
            field(&start, 8, 4, "header").map_err(|_| "truncated header")? as usize,
            12,
        ),
        v => return Err(format!(".npy version {v} is not supported")),
    };
    if len > MAX_NPY_HEADER {
        return Err(format!(
            "a header of {len} bytes, more than the {MAX_NPY_HEADER} read"
        ));
    }
    let data_at = at + len;
    if data_at > size {
        return Err("truncated header".into());
    }
    if start.len() < data_at {
        let have = start.len();
        start.resize(data_at, 0);
        r.fill(&mut start[have..])?;
    }
    let header = std::str::from_utf8(&start[at..data_at]).map_err(|_| "the header is not text")?;
    let descr = quoted_value(header, "descr").ok_or("the header has no descr")?;
    let fortran = value_after(header, "fortran_order")
        .map(|v| v.starts_with("True"))
        .ok_or("the header has no fortran_order")?;
    let shape = shape(header).ok_or("the header's shape is not a tuple of sizes")?;
    let kind = Kind::parse(descr)?;
    let count = shape
        .iter()
        .try_fold(1usize, |n, &d| n.checked_mul(d))
        .ok_or("the shape overflows")?;
    let body = size - data_at;
    if Some(body) != count.checked_mul(kind.width) {
        return Err(format!(
            "{body} data bytes for shape {} of {} (expected {})",
            clip(&format!("{shape:?}")),
            clip(descr),
            count.saturating_mul(kind.width)
        ));
    }
    if count > *budget {
        return Err(format!(
            "{count} values, more than the {} left of the {MAX_VALUES} lawer reads of one archive",
            *budget
        ));
    }
    *budget -= count;
    // The body's first bytes may already be in `start` (a header shorter than 2 bytes).
    let mut pending = start.split_off(data_at);
    let mut data: Vec<f64> = Vec::with_capacity(count);
    let mut chunk = vec![0u8; body.min(1 << 16)];
    let mut left = body - pending.len();
    while data.len() < count {
        let n = left.min(chunk.len());
        r.fill(&mut chunk[..n])?;
        left -= n;
        pending.extend_from_slice(&chunk[..n]);
        let whole = pending.len() - pending.len() % kind.width;
        data.extend(
            pending[..whole]
                .chunks_exact(kind.width)
                .map(|c| kind.value(c)),
        );
        pending.drain(..whole);
    }
    if fortran && shape.len() > 1 {
        data = c_order(&data, &shape);
    }
    Ok((shape, data))
}

/// The quoted string after `'key':`.
fn quoted_value<'h>(header: &'h str, key: &str) -> Option<&'h str> {
    let v = value_after(header, key)?;
    let quote = v.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let rest = &v[1..];
    rest.find(quote).map(|end| &rest[..end])
}

/// The text after `'key':`, trimmed.
fn value_after<'h>(header: &'h str, key: &str) -> Option<&'h str> {
    let at = header
        .find(&format!("'{key}'"))
        .or_else(|| header.find(&format!("\"{key}\"")))?;
    let rest = &header[at + key.len() + 2..];
    Some(rest.trim_start().strip_prefix(':')?.trim_start())
}

fn shape(header: &str) -> Option<Vec<usize>> {
    let v = value_after(header, "shape")?.strip_prefix('(')?;
    let inner = &v[..v.find(')')?];
    inner
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| d.trim_end_matches('L').parse().ok())
        .collect()
}

/// A Fortran-order array's values in C order.
fn c_order(data: &[f64], shape: &[usize]) -> Vec<f64> {
    let mut strides = Vec::with_capacity(shape.len());
    let mut stride = 1usize;
    for &d in shape {
        strides.push(stride);
        stride *= d;
    }
    (0..data.len())
        .map(|c| {
            // C index -> multi-index -> Fortran offset.
            let (mut rest, mut offset) = (c, 0usize);
            for k in (0..shape.len()).rev() {
                offset += (rest % shape[k]) * strides[k];
                rest /= shape[k];
            }
            data[offset]
        })
        .collect()
}

/// An `.npy` element type.
struct Kind {
    code: u8,
    width: usize,
    big_endian: bool,
}

impl Kind {
    fn parse(descr: &str) -> Result<Self, String> {
        let bytes = descr.as_bytes();
        let unsupported = || {
            format!(
                "element type '{}' is not supported (use floats, integers or bool)",
                clip(descr)
            )
        };
        let (order, code, width) = match bytes {
            [o @ (b'<' | b'>' | b'|' | b'='), c, w @ ..] => (*o, *c, w),
            _ => return Err(unsupported()),
        };
        let width: usize = std::str::from_utf8(width)
            .ok()
            .and_then(|w| w.parse().ok())
            .ok_or_else(unsupported)?;
        let ok = match code {
            b'f' => width == 4 || width == 8,
            b'i' | b'u' => matches!(width, 1 | 2 | 4 | 8),
            b'b' => width == 1,
            _ => false,
        };
        if !ok {
            return Err(unsupported());
        }
        Ok(Kind {
            code,
            width,
            big_endian: order == b'>',
        })
    }

    fn value(&self, c: &[u8]) -> f64 {
        let mut b = [0u8; 8];
        b[..self.width].copy_from_slice(c);
        if self.big_endian {
            b[..self.width].reverse();
        }
        let raw = u64::from_le_bytes(b);
        let shift = 64 - 8 * self.width as u32;
        match (self.code, self.width) {
            (b'f', 4) => f64::from(f32::from_bits(raw as u32)),
            (b'f', _) => f64::from_bits(raw),
            // Sign-extend from the element's width.
            (b'i', _) => (((raw << shift) as i64) >> shift) as f64,
            (b'b', _) => f64::from(u8::from(raw != 0)),
            _ => raw as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> Vec<u8> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/batch/");
        std::fs::read(format!("{path}{name}")).expect("fixture")
    }

    #[test]
    fn reads_every_element_type_and_order_numpy_writes() {
        let arrays = parse(&fixture("dtypes.npz")).unwrap();
        let get = |name: &str| arrays.iter().find(|a| a.name == name).unwrap();
        let count = |n: usize| (0..n).map(|i| i as f64).collect::<Vec<_>>();
        assert_eq!(
            (get("f4").shape.clone(), get("f4").data.clone()),
            (vec![2, 3], count(6))
        );
        assert_eq!(get("f8_big").data, count(6));
        assert_eq!(get("i2").data, vec![-3.0, -2.0, -1.0, 0.0, 1.0, 2.0]);
        assert_eq!(get("u1").data, count(4));
        assert_eq!(get("b1").data, vec![0.0, 1.0, 1.0]);
        // Stored column by column, read back in C order.
        assert_eq!(get("fortran").shape, vec![3, 4]);
        assert_eq!(get("fortran").data, count(12));
        assert_eq!(
            (get("scalar").shape.len(), get("scalar").data.clone()),
            (0, vec![7.5])
        );
    }

    #[test]
    fn stored_and_deflated_archives_agree() {
        let stored = parse(&fixture("pendulum-600.npz")).unwrap();
        let deflated = parse(&fixture("pendulum-600-compressed.npz")).unwrap();
        for a in &stored {
            let b = deflated.iter().find(|b| b.name == a.name).unwrap();
            assert_eq!(a.shape, b.shape, "{}", a.name);
            assert_eq!(a.data, b.data, "{}", a.name);
        }
    }

    #[test]
    fn damaged_archives_are_errors_not_panics() {
        let good = fixture("pendulum-600-compressed.npz");
        assert!(parse(&good).is_ok());
        assert!(parse(b"s0,s1,a0\n")
            .unwrap_err()
            .0
            .contains("not a zip archive"));
        // Every truncation, and a flipped bit at many offsets: an error or (where the bit
        // only touched a name or a timestamp) a parse, never a panic.
        for cut in (0..good.len()).step_by(97) {
            assert!(parse(&good[..cut]).is_err(), "cut at {cut}");
        }
        let mut crc_errors = 0;
        for at in (0..good.len()).step_by(13) {
            let mut bad = good.clone();
            bad[at] ^= 0x10;
            if let Err(e) = parse(&bad) {
                crc_errors += usize::from(e.0.contains("CRC") || e.0.contains("inflate"));
            }
        }
        assert!(crc_errors > 0, "a flipped data bit is caught");
    }
}
