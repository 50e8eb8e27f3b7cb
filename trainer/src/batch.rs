//! Batch data as `lawer fit` takes it in: a CSV or `.npz` file of logged transitions
//! ([`crate::transitions_file`]), thinned while it streams when the state kernel is known
//! ([`crate::thinning`]), so that only the transitions the fit keeps are ever held.

use crate::history::Transition;
use crate::npz::Array;
use crate::offline::episodes::Episodes;
use crate::thinning::{Thinner, Thinning};
use crate::transitions_file::{self, Columns, FileError};
use core::f64::consts::PI;
use lawer_shared::kernel::Kernel;
use sha2::{Digest, Sha256};
use std::io::BufRead;

/// The formats `lawer fit` reads, told apart by the file's first bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Text: a header naming the columns, one transition per line.
    Csv,
    /// A numpy archive (a zip file) of the five arrays of [`crate::npz::transitions::NPZ_ARRAYS`].
    Npz,
    /// The same arrays in memory ([`load_arrays`], the Python face).
    Arrays,
}

impl Format {
    /// `.npz` when `start` is a zip file's signature, otherwise CSV.
    pub fn sniff(start: &[u8]) -> Self {
        if start.starts_with(b"PK\x03\x04") || start.starts_with(b"PK\x05\x06") {
            Format::Npz
        } else {
            Format::Csv
        }
    }
}

/// What was read and what was kept.
#[derive(Clone, Debug, PartialEq)]
pub struct Batch<const S: usize, const A: usize> {
    /// The transitions the fit uses (all of them without thinning).
    pub transitions: Vec<Transition<S, A>>,
    /// Transitions in the file.
    pub read: usize,
    /// The file's format.
    pub format: Format,
    /// Cells of the thinning grid the data visit (`None` without thinning).
    pub cells: Option<usize>,
    /// Angle values (of `s` and `s'`) outside `[-pi, pi)` that were wrapped on read.
    pub wrapped: usize,
    /// The file's episodes, recovered from the order of its rows (before any thinning).
    pub episodes: Episodes<S>,
    /// SHA-256 of every transition read (after angle wrapping, before thinning), as
    /// little-endian `f64`s `s, a, r, s'` and a terminal byte: the data's identity in the
    /// snapshot, the same for a CSV, an `.npz` and numpy arrays of the same values.
    pub digest: [u8; 32],
}

/// Wraps the angle dims of `t`'s states into `[-pi, pi)` ([`lawer_shared::angle::wrap`]), as
/// every state of the plants is: a log may hold multi-turn values (an encoder's count, `6 pi`
/// plus a small angle), and the runtime looks its queries up among support points in that
/// range. Values already in range are kept bit for bit. Returns how many were wrapped.
pub fn wrap_angles<const S: usize, const A: usize>(
    t: &mut Transition<S, A>,
    angles: &[bool; S],
) -> usize {
    let mut wrapped = 0;
    for (k, _) in angles.iter().enumerate().filter(|(_, a)| **a) {
        for x in [&mut t.s[k], &mut t.next[k]] {
            if !(-PI..PI).contains(x) {
                *x = lawer_shared::angle::wrap(*x);
                wrapped += 1;
            }
        }
    }
    wrapped
}

/// Where the transitions go as they are read.
enum Sink<const S: usize, const A: usize> {
    All(Vec<Transition<S, A>>),
    Thin(Box<Thinner<S, A>>),
}

/// What every transition read goes through, whatever it was read from: angle wrapping, the
/// episodes, the content digest, then the sink (kept whole or thinned).
struct Loader<const S: usize, const A: usize> {
    sink: Sink<S, A>,
    angles: [bool; S],
    wrapped: usize,
    episodes: Episodes<S>,
    digest: Sha256,
}

impl<const S: usize, const A: usize> Loader<S, A> {
    fn new(
        (low, high): (&[f64; A], &[f64; A]),
        angles: &[bool; S],
        thin: Option<(Kernel<f64, S>, Thinning)>,
    ) -> Self {
        let sink = match thin {
            Some((kernel, rule)) => Sink::Thin(Box::new(Thinner::new(kernel, (*low, *high), rule))),
            None => Sink::All(Vec::new()),
        };
        Loader {
            sink,
            angles: *angles,
            wrapped: 0,
            episodes: Episodes::default(),
            digest: Sha256::new(),
        }
    }

    fn push(&mut self, mut t: Transition<S, A>) {
        self.wrapped += wrap_angles(&mut t, &self.angles);
        self.episodes.push(&t.s, &t.next, t.terminal);
        let values = t.s.iter().chain(&t.a).chain([&t.r]).chain(&t.next);
        values.for_each(|x| self.digest.update(x.to_le_bytes()));
        self.digest.update([u8::from(t.terminal)]);
        match &mut self.sink {
            Sink::All(v) => v.push(t),
            Sink::Thin(thin) => thin.push(t),
        }
    }

    fn finish(self, read: usize, format: Format) -> Batch<S, A> {
        let digest = self.digest.finalize().into();
        let (transitions, cells) = match self.sink {
            Sink::All(transitions) => (transitions, None),
            Sink::Thin(thin) => {
                let cells = thin.cells();
                (thin.finish(), Some(cells))
            }
        };
        Batch {
            transitions,
            read,
            format,
            cells,
            wrapped: self.wrapped,
            episodes: self.episodes,
            digest,
        }
    }
}

/// Reads `input` (CSV with header `columns`, or `.npz`, whichever its first bytes say),
/// checking every value against the action bounds; with `thin`, each transition goes
/// through the thinning under that state kernel as soon as it is read.
pub fn load<const S: usize, const A: usize>(
    mut input: impl BufRead,
    columns: &Columns,
    (low, high): (&[f64; A], &[f64; A]),
    angles: &[bool; S],
    thin: Option<(Kernel<f64, S>, Thinning)>,
) -> Result<Batch<S, A>, FileError> {
    let mut loader = Loader::new((low, high), angles, thin);
    let mut push = |t| loader.push(t);
    let start = input
        .fill_buf()
        .map_err(|e| FileError::whole(format!("cannot read: {e}")))?;
    let format = Format::sniff(start);
    let read = match format {
        Format::Csv => transitions_file::read_columns_into(input, columns, low, high, &mut push)?,
        Format::Npz | Format::Arrays => {
            let mut bytes = Vec::new();
            input
                .read_to_end(&mut bytes)
                .map_err(|e| FileError::whole(format!("cannot read: {e}")))?;
            crate::npz::transitions::read_npz(&bytes, low, high, &mut push)?
        }
    };
    Ok(loader.finish(read, format))
}

/// [`load`] for arrays in memory under the `.npz` names ([`crate::npz::transitions::NPZ_ARRAYS`]):
/// the same checks, wrapping, digest and thinning.
pub fn load_arrays<const S: usize, const A: usize>(
    arrays: &[Array],
    (low, high): (&[f64; A], &[f64; A]),
    angles: &[bool; S],
    thin: Option<(Kernel<f64, S>, Thinning)>,
) -> Result<Batch<S, A>, FileError> {
    let mut loader = Loader::new((low, high), angles, thin);
    let read = crate::npz::transitions::read_arrays(arrays, low, high, |t| loader.push(t))?;
    Ok(loader.finish(read, Format::Arrays))
}

/// Thins transitions already in memory (the kernel was chosen after reading).
pub fn thin<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: Kernel<f64, S>,
    bounds: ([f64; A], [f64; A]),
    rule: Thinning,
) -> (Vec<Transition<S, A>>, usize) {
    let mut thinner = Thinner::new(kernel, bounds, rule);
    data.iter().for_each(|t| thinner.push(*t));
    let cells = thinner.cells();
    (thinner.finish(), cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open(name: &str) -> std::io::BufReader<std::fs::File> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/batch/");
        std::io::BufReader::new(std::fs::File::open(format!("{path}{name}")).unwrap())
    }

    fn load2(
        name: &str,
        thin: Option<(Kernel<f64, 2>, Thinning)>,
    ) -> Result<Batch<2, 1>, FileError> {
        load::<2, 1>(
            open(name),
            &Columns::standard(2, 1),
            (&[-5.0], &[5.0]),
            &[true, false],
            thin,
        )
    }

    #[test]
    fn csv_and_npz_hold_the_same_transitions() {
        let csv = load2("pendulum-600.csv", None).unwrap();
        assert_eq!((csv.read, csv.format), (600, Format::Csv));
        for name in ["pendulum-600.npz", "pendulum-600-compressed.npz"] {
            let npz = load2(name, None).unwrap();
            assert_eq!(npz.format, Format::Npz);
            assert_eq!(npz.transitions, csv.transitions, "{name}");
        }
    }

    #[test]
    fn bad_archives_name_what_is_wrong() {
        let e = load2("no-terminals.npz", None).unwrap_err().to_string();
        assert!(
            e.contains("no terminals array") && e.contains("found observations"),
            "{e}"
        );
        let e = load2("bad-shape.npz", None).unwrap_err().to_string();
        assert!(
            e.contains("actions has shape [10, 2], expected (N, 1)"),
            "{e}"
        );
        let e = load::<2, 1>(
            open("pendulum-600.npz"),
            &Columns::standard(2, 1),
            (&[-1.0], &[1.0]),
            &[true, false],
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("outside the bounds [-1, 1]"), "{e}");
    }

    #[test]
    fn thinning_while_streaming_equals_thinning_afterwards() {
        let kernel = Kernel::from_bandwidth(&[30.0, 3.0], [true, false]);
        let rule = Thinning {
            cell: 0.5,
            per_cell: 2,
            seed: 0,
            stratify: true,
        };
        let all = load2("pendulum-600.csv", None).unwrap();
        let streamed = load2("pendulum-600.npz", Some((kernel, rule))).unwrap();
        let (after, cells) = thin(&all.transitions, kernel, ([-5.0], [5.0]), rule);
        assert_eq!(streamed.transitions, after);
        assert_eq!(streamed.cells, Some(cells));
        assert_eq!(streamed.read, 600);
        assert!(after.len() < 600, "the exploring data revisit cells");
    }

    #[test]
    fn multi_turn_angles_are_wrapped_on_read_and_in_range_ones_kept_exactly() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../fixtures/batch/pendulum-600.csv"
        ))
        .unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        let cols: Vec<&str> = header.split(',').collect();
        let angle_cols: Vec<usize> = (0..cols.len())
            .filter(|&i| cols[i] == "s0" || cols[i] == "next_s0")
            .collect();
        assert_eq!(angle_cols.len(), 2, "{header}");
        // The same log as an encoder would count it: three turns on.
        let mut shifted = format!("{header}\n");
        for line in lines {
            let row: Vec<String> = line
                .split(',')
                .enumerate()
                .map(|(i, v)| match angle_cols.contains(&i) {
                    true => format!("{:?}", v.parse::<f64>().unwrap() + 6.0 * PI),
                    false => v.to_string(),
                })
                .collect();
            shifted.push_str(&row.join(","));
            shifted.push('\n');
        }
        let read = |input: &[u8], angles: [bool; 2]| {
            load::<2, 1>(
                input,
                &Columns::standard(2, 1),
                (&[-5.0], &[5.0]),
                &angles,
                None,
            )
            .unwrap()
        };
        let plain = read(text.as_bytes(), [true, false]);
        let turned = read(shifted.as_bytes(), [true, false]);
        assert_eq!((plain.wrapped, turned.wrapped), (0, 1200));
        for (p, t) in plain.transitions.iter().zip(&turned.transitions) {
            assert!((p.s[0] - t.s[0]).abs() < 1e-12, "{p:?} {t:?}");
            assert!((p.next[0] - t.next[0]).abs() < 1e-12);
            assert_eq!((p.s[1], p.a, p.r), (t.s[1], t.a, t.r));
        }
        // In-range values stay bit for bit (the data of every earlier result).
        assert_eq!(
            plain.transitions,
            load2("pendulum-600.csv", None).unwrap().transitions
        );
        // Without the angle dim, nothing is wrapped.
        assert_eq!(read(shifted.as_bytes(), [false, false]).wrapped, 0);
    }
}
