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

mod npy;
pub mod transitions;
mod zip;

use crate::transitions_file::clip;
use std::fmt;
use std::io::Read;
use zip::{Directory, Entry};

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
        // numpy keeps the last of two members of one name, a reader that stops at the first
        // the first: two readers of one file would see different data.
        if entries
            .iter()
            .any(|e: &Entry| e.array_name() == entry.array_name())
        {
            return err(format!(
                "the archive holds two members named {}",
                clip(entry.array_name())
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

/// Little-endian integer of `n <= 8` bytes at `at`, if `bytes` hold them all.
fn le(bytes: &[u8], at: usize, n: usize) -> Option<u64> {
    let end = at.checked_add(n).filter(|&e| e <= bytes.len());
    end.and_then(|e| bytes.get(at..e))
        .map(|b| b.iter().rev().fold(0u64, |v, &x| (v << 8) | u64::from(x)))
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
