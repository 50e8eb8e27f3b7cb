//! Transition files: the batch data `lawer fit` learns from and `lawer train --save-data`
//! writes.
//!
//! A header line names the columns, then one transition per line, separated by commas or
//! whitespace. The header decides which column is which, in any order ([`Columns`]): the
//! state columns (`s0`, `s1`, .. unless named otherwise), the action columns (`a0`, ..), the
//! reward (`r` or `reward`), the next state (`next_` and the state column's name) and
//! `terminal` (or `done`, 0 or 1). A header that does not name exactly these columns is
//! refused with the columns expected and found. Lines are read one at a time, so a file is
//! never held in memory whole; every problem is reported with its line and column.
//!
//! Every read is bounded: a line is at most [`MAX_LINE_BYTES`] (a longer one, or a stream
//! without line ends such as `/dev/zero`, is an error naming the line as soon as the limit
//! is passed), lines must be UTF-8, and an error quotes at most [`CLIP_CHARS`] characters
//! of the input ([`clip`]). A UTF-8 byte order mark before the header is skipped.
//!
//! numpy archives (`.npz`, [`crate::npz::transitions`]) hold the same transitions as five
//! named arrays.

use crate::history::Transition;
use std::fmt;
use std::io::{BufRead, Read, Write};

/// The longest line read: 1 MiB, thousands of times a line of the widest transition
/// (6 state, 3 action dims: 17 numbers of at most 25 characters).
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// The most characters of the input an error message quotes ([`clip`]).
pub const CLIP_CHARS: usize = 100;

/// `text` as an error message quotes it: the whole of it when at most [`CLIP_CHARS`]
/// characters, else its first [`CLIP_CHARS`] and an ellipsis with the length left out.
pub fn clip(text: &str) -> String {
    clip_to(text, CLIP_CHARS)
}

/// [`clip`] to `chars` characters.
fn clip_to(text: &str, chars: usize) -> String {
    match text.char_indices().nth(chars) {
        None => text.to_string(),
        Some((end, _)) => format!("{}… ({} bytes)", &text[..end], text.len()),
    }
}

/// What is wrong with a transition file, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct FileError {
    /// 1-based line (0: the file as a whole).
    pub line: usize,
    /// 1-based column (0: the line as a whole).
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.column) {
            (0, _) => write!(f, "{}", self.message),
            (l, 0) => write!(f, "line {l}: {}", self.message),
            (l, c) => write!(f, "line {l}, column {c}: {}", self.message),
        }
    }
}

impl std::error::Error for FileError {}

impl FileError {
    /// A problem with the file as a whole (no line or column to point at).
    pub fn whole(message: impl Into<String>) -> Self {
        FileError {
            line: 0,
            column: 0,
            message: message.into(),
        }
    }
}

/// The header `lawer` writes for `S` state and `A` action dims.
pub fn header(s: usize, a: usize) -> String {
    let mut cols: Vec<String> = (0..s).map(|k| format!("s{k}")).collect();
    cols.extend((0..a).map(|k| format!("a{k}")));
    cols.push("r".into());
    cols.extend((0..s).map(|k| format!("next_s{k}")));
    cols.push("terminal".into());
    cols.join(",")
}

/// The names of a file's columns: state and action columns by name; the reward, next-state
/// and terminal columns follow from them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Columns {
    /// The state columns, in state order.
    pub state: Vec<String>,
    /// The action columns, in action order.
    pub action: Vec<String>,
}

impl Columns {
    /// The names `lawer` writes: `s0..`, `a0..`.
    pub fn standard(s: usize, a: usize) -> Self {
        Columns {
            state: (0..s).map(|k| format!("s{k}")).collect(),
            action: (0..a).map(|k| format!("a{k}")).collect(),
        }
    }

    /// Every column in transition order (state, action, reward, next state, terminal), each
    /// with the names it may have.
    fn expected(&self) -> Vec<Vec<String>> {
        let mut cols: Vec<Vec<String>> = self.state.iter().map(|n| vec![n.clone()]).collect();
        cols.extend(self.action.iter().map(|n| vec![n.clone()]));
        cols.push(vec!["r".into(), "reward".into()]);
        cols.extend(self.state.iter().map(|n| vec![format!("next_{n}")]));
        cols.push(vec!["terminal".into(), "done".into()]);
        cols
    }

    /// For each column in transition order, its position in `header`; or why the header does
    /// not match.
    fn locate(&self, header: &[&str]) -> Result<Vec<usize>, String> {
        let found: Vec<String> = header.iter().map(|h| h.trim().to_lowercase()).collect();
        let expected = self.expected();
        let mut order = Vec::with_capacity(expected.len());
        let mut missing = Vec::new();
        for names in &expected {
            let hits: Vec<usize> = (0..found.len())
                .filter(|&i| names.iter().any(|n| n.to_lowercase() == found[i]))
                .collect();
            match hits.as_slice() {
                [i] => order.push(*i),
                [] => missing.push(names.join("|")),
                _ => return Err(format!("column {} appears more than once", clip(&names[0]))),
            }
        }
        let unexpected: Vec<&str> = (0..found.len())
            .filter(|i| !order.contains(i))
            .map(|i| header[i].trim())
            .collect();
        if missing.is_empty() && unexpected.is_empty() {
            return Ok(order);
        }
        let names: Vec<String> = expected.iter().map(|n| n.join("|")).collect();
        let found = header.iter().map(|h| h.trim()).collect::<Vec<_>>();
        Err(format!(
            "the header does not name the expected columns: expected {} (any order), found {}{}{}",
            clip(&names.join(",")),
            // What is quoted of the header, found and unexpected, is at most CLIP_CHARS.
            clip_to(&found.join(","), CLIP_CHARS * 3 / 5),
            if missing.is_empty() {
                String::new()
            } else {
                format!("; missing {}", clip(&missing.join(",")))
            },
            if unexpected.is_empty() {
                String::new()
            } else {
                format!(
                    "; unexpected {}",
                    clip_to(&unexpected.join(","), CLIP_CHARS * 2 / 5)
                )
            },
        ))
    }
}

/// Writes transitions as CSV (values printed so that they read back bit for bit).
pub fn write<const S: usize, const A: usize>(
    out: &mut impl Write,
    data: &[Transition<S, A>],
) -> std::io::Result<()> {
    writeln!(out, "{}", header(S, A))?;
    for t in data {
        let mut line = String::new();
        for v in t.s.iter().chain(&t.a).chain([&t.r]).chain(&t.next) {
            line.push_str(&format!("{v:?},"));
        }
        line.push_str(if t.terminal { "1" } else { "0" });
        writeln!(out, "{line}")?;
    }
    Ok(())
}

fn split(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Reads transitions with `S` state and `A` action dims and the standard column names
/// ([`read_columns`]).
pub fn read<const S: usize, const A: usize>(
    input: impl BufRead,
    low: &[f64; A],
    high: &[f64; A],
) -> Result<Vec<Transition<S, A>>, FileError> {
    read_columns(input, &Columns::standard(S, A), low, high)
}

/// Reads transitions with `S` state and `A` action dims whose header names `columns` (in any
/// order), checking every value: the header, the column count, numbers, finiteness, actions
/// within `[low, high]`, `terminal` in {0, 1}.
pub fn read_columns<const S: usize, const A: usize>(
    input: impl BufRead,
    columns: &Columns,
    low: &[f64; A],
    high: &[f64; A],
) -> Result<Vec<Transition<S, A>>, FileError> {
    let mut out = Vec::new();
    read_columns_into(input, columns, low, high, |t| out.push(t))?;
    Ok(out)
}

/// [`read_columns`], handing each transition to `sink` as soon as its line is checked (so a
/// caller that thins or counts never holds the file's rows); returns how many there were.
pub fn read_columns_into<const S: usize, const A: usize>(
    mut input: impl BufRead,
    columns: &Columns,
    low: &[f64; A],
    high: &[f64; A],
    mut sink: impl FnMut(Transition<S, A>),
) -> Result<usize, FileError> {
    let width = 2 * S + A + 2;
    let mut count = 0usize;
    let mut order: Option<Vec<usize>> = None;
    let mut raw = Vec::new();
    for n in 1.. {
        let Some(line) = next_line(&mut input, &mut raw, n)? else {
            break;
        };
        // A byte order mark (as some spreadsheets write) is not part of the first column's name.
        let line = if n == 1 {
            line.strip_prefix('\u{feff}').unwrap_or(line)
        } else {
            line
        };
        if line.trim().is_empty() {
            continue;
        }
        let cols = split(line.trim_end_matches(['\n', '\r']));
        if order.is_none() {
            if cols.iter().all(|c| c.parse::<f64>().is_ok()) {
                return Err(FileError {
                    line: n,
                    column: 0,
                    message: format!(
                        "the first line must be a header naming the columns, e.g. {}",
                        header(S, A)
                    ),
                });
            }
            order = Some(columns.locate(&cols).map_err(|message| FileError {
                line: n,
                column: 0,
                message,
            })?);
            continue;
        }
        if cols.len() != width {
            return Err(FileError {
                line: n,
                column: 0,
                message: format!(
                    "{} columns, expected {width} ({} state, {A} action, reward, {} next state, terminal)",
                    cols.len(),
                    S,
                    S
                ),
            });
        }
        sink(row::<S, A>(
            &cols,
            order.as_deref().unwrap_or(&[]),
            n,
            low,
            high,
        )?);
        count += 1;
    }
    if count == 0 {
        return Err(FileError::whole("no transitions in the file"));
    }
    Ok(count)
}

/// Reads line `n` (with its line end) into `raw`, at most [`MAX_LINE_BYTES`] and the line
/// end: `None` at the end of the input; an error for a longer line (after reading only one
/// byte past the limit), a read error, or bytes that are not UTF-8.
fn next_line<'r>(
    input: &mut impl BufRead,
    raw: &'r mut Vec<u8>,
    n: usize,
) -> Result<Option<&'r str>, FileError> {
    let error = |message: String| FileError {
        line: n,
        column: 0,
        message,
    };
    raw.clear();
    let limit = MAX_LINE_BYTES as u64 + 1;
    let got = input
        .by_ref()
        .take(limit)
        .read_until(b'\n', raw)
        .map_err(|e| error(format!("cannot read: {e}")))?;
    if got == 0 {
        return Ok(None);
    }
    let content = raw.len() - usize::from(raw.ends_with(b"\n"));
    if content > MAX_LINE_BYTES {
        return Err(error(format!(
            "longer than {} MiB, the longest line read: not a transition file?",
            MAX_LINE_BYTES >> 20
        )));
    }
    std::str::from_utf8(raw)
        .map(Some)
        .map_err(|e| error(format!("not UTF-8 text (byte {})", e.valid_up_to() + 1)))
}

/// One data line `n` of `width = 2 S + A + 2` columns as a transition, every value checked;
/// `order[c]` is the file column of transition value `c` (errors name file columns).
fn row<const S: usize, const A: usize>(
    cols: &[&str],
    order: &[usize],
    n: usize,
    low: &[f64; A],
    high: &[f64; A],
) -> Result<Transition<S, A>, FileError> {
    let width = 2 * S + A + 2;
    let mut v = vec![0.0; width];
    for (c, &file_column) in order.iter().enumerate() {
        let text = cols.get(file_column).copied().unwrap_or("");
        let c_file = file_column + 1;
        let x: f64 = text.parse().map_err(|_| FileError {
            line: n,
            column: c_file,
            message: format!("'{}' is not a number", clip(text)),
        })?;
        if !x.is_finite() {
            return Err(FileError {
                line: n,
                column: c_file,
                message: format!("'{}' is not finite", clip(text)),
            });
        }
        v[c] = x;
    }
    let mut t = Transition {
        s: [0.0; S],
        a: [0.0; A],
        r: v[S + A],
        next: [0.0; S],
        terminal: false,
    };
    t.s.copy_from_slice(&v[..S]);
    t.a.copy_from_slice(&v[S..S + A]);
    t.next.copy_from_slice(&v[S + A + 1..2 * S + A + 1]);
    for k in 0..A {
        if t.a[k] < low[k] || t.a[k] > high[k] {
            return Err(FileError {
                line: n,
                column: order.get(S + k).map_or(0, |c| c + 1),
                message: format!(
                    "action {} outside the bounds [{}, {}]",
                    t.a[k], low[k], high[k]
                ),
            });
        }
    }
    let term = v[width - 1];
    t.terminal = if term == 0.0 {
        false
    } else if term == 1.0 {
        true
    } else {
        return Err(FileError {
            line: n,
            column: order.get(width - 1).map_or(0, |c| c + 1),
            message: format!("terminal must be 0 or 1, got {term}"),
        });
    };
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read2(text: &str) -> Result<Vec<Transition<2, 1>>, FileError> {
        read::<2, 1>(text.as_bytes(), &[-5.0], &[5.0])
    }

    #[test]
    fn round_trips_bit_for_bit() {
        let t = Transition {
            s: [0.1, -1.0 / 3.0],
            a: [4.999],
            r: -1e-17,
            next: [std::f64::consts::PI, 2.0],
            terminal: true,
        };
        let mut buf = Vec::new();
        write(&mut buf, &[t, t]).unwrap();
        assert_eq!(
            read2(std::str::from_utf8(&buf).unwrap()).unwrap(),
            vec![t, t]
        );
        // Whitespace-separated input works too.
        let ws = "s0 s1 a0 reward next_s0 next_s1 done\n0 1 2 -1 0.5 1.5 0\n";
        assert_eq!(read2(ws).unwrap()[0].a, [2.0]);
    }

    #[test]
    fn every_problem_names_its_line_and_column() {
        let h = "s0,s1,a0,r,next_s0,next_s1,terminal\n";
        let cases = [
            (format!("{h}1,2,3\n"), "line 2: 3 columns"),
            (
                format!("{h}1,2,x,4,5,6,0\n"),
                "line 2, column 3: 'x' is not a number",
            ),
            (
                format!("{h}1,2,3,4,5,6,0\n1,NaN,3,4,5,6,0\n"),
                "line 3, column 2: 'NaN' is not finite",
            ),
            (
                format!("{h}1,2,7,4,5,6,0\n"),
                "line 2, column 3: action 7 outside the bounds",
            ),
            (
                format!("{h}1,2,3,4,5,6,2\n"),
                "line 2, column 7: terminal must be 0 or 1",
            ),
            (h.to_string(), "no transitions"),
            (String::new(), "no transitions"),
            (
                "1,2,3,4,5,6,0\n".to_string(),
                "line 1: the first line must be a header",
            ),
            (
                "s0,s1,a0,r,n0,n1,terminal\n1,2,3,4,5,6,0\n".to_string(),
                "line 1: the header does not name the expected columns: expected s0,s1,a0,r|reward,next_s0,next_s1,terminal|done (any order), found s0,s1,a0,r,n0,n1,terminal; missing next_s0,next_s1; unexpected n0,n1",
            ),
            (
                "s0,s0,a0,r,next_s0,next_s1,terminal\n".to_string(),
                "line 1: column s0 appears more than once",
            ),
            (
                "s0,s1,a0,r,next_s0,next_s1,terminal,extra\n".to_string(),
                "line 1: the header does not name the expected columns",
            ),
        ];
        for (text, want) in cases {
            let e = read2(&text).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e:?} should start with {want:?}");
        }
    }

    #[test]
    fn lines_are_bounded_a_bom_is_skipped_and_errors_quote_little() {
        let h = "s0,s1,a0,r,next_s0,next_s1,terminal\n";
        let row = "1,2,3,4,5,6,0\n";
        // A byte order mark before the header.
        let bom = format!("\u{feff}{h}{row}");
        assert_eq!(read2(&bom).unwrap(), read2(&format!("{h}{row}")).unwrap());
        // ... but only there: elsewhere it is part of a value.
        let e = read2(&format!("{h}\u{feff}{row}")).unwrap_err().to_string();
        assert!(e.starts_with("line 2, column 1:"), "{e}");
        // A line of exactly the limit is read; one byte more is refused, naming the line.
        let data = row.trim_end();
        let pad = |len: usize| format!("{data}{}\n", " ".repeat(len - data.len()));
        let at_limit = format!("{h}{}", pad(MAX_LINE_BYTES));
        assert_eq!(read2(&at_limit).unwrap().len(), 1);
        let over = format!("{h}{row}{}", pad(MAX_LINE_BYTES + 1));
        let e = read2(&over).unwrap_err().to_string();
        assert!(e.starts_with("line 3: longer than 1 MiB"), "{e}");
        // A stream without line ends: refused after the limit, not read to its end.
        let endless = std::io::BufReader::new(std::io::repeat(b'0'));
        let e = read::<2, 1>(endless, &[-5.0], &[5.0]).unwrap_err();
        assert_eq!((e.line, e.column), (1, 0));
        // Not text.
        let e = read::<2, 1>(&b"s0,s1\xff\n"[..], &[-5.0], &[5.0]).unwrap_err();
        assert_eq!(e.to_string(), "line 1: not UTF-8 text (byte 6)");
        // A long value is quoted to CLIP_CHARS characters.
        let long = "x".repeat(10_000);
        let e = read2(&format!("{h}{long},2,3,4,5,6,0\n"))
            .unwrap_err()
            .to_string();
        assert!(e.len() < 200 && e.contains("… (10000 bytes)"), "{e}");
        let wide: Vec<String> = (0..10_000).map(|k| format!("column{k}")).collect();
        let e = read2(&wide.join(",")).unwrap_err().to_string();
        assert!(e.len() < 600, "{e}");
        assert_eq!(clip("short"), "short");
        assert_eq!(clip(&"é".repeat(CLIP_CHARS)), "é".repeat(CLIP_CHARS));
        let cut = clip(&"é".repeat(CLIP_CHARS + 1));
        assert!(cut.starts_with(&"é".repeat(CLIP_CHARS)) && cut.ends_with("… (202 bytes)"));
    }

    /// The header decides: the same data with the columns in another order (and the reward
    /// and terminal under their other names) reads as the same transitions, and a value error
    /// names the file's column.
    #[test]
    fn columns_are_found_by_name_in_any_order() {
        let plain = "s0,s1,a0,r,next_s0,next_s1,terminal\n0.1,-2,1.5,-0.3,0.2,-1.9,0\n0.4,1,-1,-0.1,0.5,1.1,1\n";
        let shuffled = "terminal,next_s1,A0,s1,reward,s0,next_s0\n0,-1.9,1.5,-2,-0.3,0.1,0.2\n1,1.1,-1,1,-0.1,0.4,0.5\n";
        assert_eq!(read2(plain).unwrap(), read2(shuffled).unwrap());
        let bad = "terminal,next_s1,a0,s1,reward,s0,next_s0\n0,-1.9,9,-2,-0.3,0.1,0.2\n";
        let e = read2(bad).unwrap_err().to_string();
        assert!(e.starts_with("line 2, column 3: action 9 outside"), "{e}");
        // Named columns: theta, omega, torque.
        let named = "omega,theta,torque,r,next_theta,next_omega,done\n-2,0.1,1.5,-0.3,0.2,-1.9,0\n1,0.4,-1,-0.1,0.5,1.1,1\n";
        let cols = Columns {
            state: vec!["theta".into(), "omega".into()],
            action: vec!["torque".into()],
        };
        let t = read_columns::<2, 1>(named.as_bytes(), &cols, &[-5.0], &[5.0]).unwrap();
        assert_eq!(t, read2(plain).unwrap());
        // The same file with the standard names expected is refused, naming both sides.
        let e = read2(named).unwrap_err().to_string();
        assert!(
            e.contains("expected s0,s1,a0") && e.contains("found omega,theta,torque"),
            "{e}"
        );
    }
}
