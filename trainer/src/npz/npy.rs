//! The `.npy` arrays of an archive: the header (magic, version, `descr`, `fortran_order`,
//! `shape`), checked against the member's size and the values left to read before any data
//! are, and the data, converted to `f64` in C order.

use super::{le, MAX_NPY_HEADER, MAX_VALUES};
use crate::transitions_file::clip;

/// An `.npy` file of `size` bytes read through `fill` (which fills a buffer or says why
/// not): its shape and values (C order). The header is read first and must account for
/// exactly `size` bytes and at most `budget` values (taken from it).
pub(super) fn read(
    mut fill: impl FnMut(&mut [u8]) -> Result<(), String>,
    size: usize,
    budget: &mut usize,
) -> Result<(Vec<usize>, Vec<f64>), String> {
    let (mut start, at, data_at) = header_bytes(&mut fill, size)?;
    let header = std::str::from_utf8(&start[at..data_at]).map_err(|_| "the header is not text")?;
    let body = size - data_at;
    let layout = Layout::parse(header, body)?;
    if layout.count > *budget {
        return Err(format!(
            "{} values, more than the {} left of the {MAX_VALUES} lawer reads of one archive",
            layout.count, *budget
        ));
    }
    *budget -= layout.count;
    // The body's first bytes may already be in `start` (a header shorter than 2 bytes).
    let pending = start.split_off(data_at);
    let mut data = values(&mut fill, pending, body, layout.count, &layout.kind)?;
    if layout.fortran && layout.shape.len() > 1 {
        data = c_order(&data, &layout.shape);
    }
    Ok((layout.shape, data))
}

/// The first bytes of an `.npy` file of `size` bytes, read through `fill` up to the end of
/// its header (and, where the file is shorter than 12 bytes, no further than that): the
/// bytes, where the header's text starts and where the data start.
fn header_bytes(
    fill: &mut impl FnMut(&mut [u8]) -> Result<(), String>,
    size: usize,
) -> Result<(Vec<u8>, usize, usize), String> {
    let mut start = vec![0u8; size.min(12)];
    fill(&mut start)?;
    if start.get(..6) != Some(b"\x93NUMPY".as_slice()) {
        return Err("not an .npy array (bad magic)".into());
    }
    let major = *start.get(6).ok_or("truncated header")?;
    let (len, at) = match major {
        1 => (le(&start, 8, 2).ok_or("truncated header")? as usize, 10),
        2 | 3 => (le(&start, 8, 4).ok_or("truncated header")? as usize, 12),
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
        fill(&mut start[have..])?;
    }
    Ok((start, at, data_at))
}

/// What an `.npy` header says of the data after it.
struct Layout {
    shape: Vec<usize>,
    kind: Kind,
    /// Whether the data are in Fortran (column-major) order.
    fortran: bool,
    /// How many values the shape holds.
    count: usize,
}

impl Layout {
    /// The layout `header` states, which must need exactly the `body` bytes that follow it.
    fn parse(header: &str, body: usize) -> Result<Self, String> {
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
        if Some(body) != count.checked_mul(kind.width) {
            return Err(format!(
                "{body} data bytes for shape {} of {} (expected {})",
                clip(&format!("{shape:?}")),
                clip(descr),
                count.saturating_mul(kind.width)
            ));
        }
        Ok(Layout {
            shape,
            kind,
            fortran,
            count,
        })
    }
}

/// The `count` values of `kind` in `body` bytes of data, of which `pending` are already read
/// and the rest are read through `fill`, a chunk at a time.
fn values(
    fill: &mut impl FnMut(&mut [u8]) -> Result<(), String>,
    mut pending: Vec<u8>,
    body: usize,
    count: usize,
    kind: &Kind,
) -> Result<Vec<f64>, String> {
    let mut data: Vec<f64> = Vec::with_capacity(count);
    let mut chunk = vec![0u8; body.min(1 << 16)];
    let mut left = body - pending.len();
    while data.len() < count {
        let n = left.min(chunk.len());
        fill(&mut chunk[..n])?;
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
    Ok(data)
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
