//! Transition files: the batch data `lawer fit` learns from and `lawer train --save-data`
//! writes.
//!
//! A header line names the columns, then one transition per line: `S` state values, `A`
//! action values, the reward, `S` next-state values and `terminal` (0 or 1), separated by
//! commas or whitespace. Lines are read one at a time, so a file is never held in memory
//! whole; every problem is reported with its line and column.

use crate::history::Transition;
use std::fmt;
use std::io::{BufRead, Write};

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

/// The header `lawer` writes for `S` state and `A` action dims.
pub fn header(s: usize, a: usize) -> String {
    let mut cols: Vec<String> = (0..s).map(|k| format!("s{k}")).collect();
    cols.extend((0..a).map(|k| format!("a{k}")));
    cols.push("r".into());
    cols.extend((0..s).map(|k| format!("next_s{k}")));
    cols.push("terminal".into());
    cols.join(",")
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

/// Reads transitions with `S` state and `A` action dims, checking every value: the column
/// count, numbers, finiteness, actions within `[low, high]`, `terminal` in {0, 1}.
pub fn read<const S: usize, const A: usize>(
    input: impl BufRead,
    low: &[f64; A],
    high: &[f64; A],
) -> Result<Vec<Transition<S, A>>, FileError> {
    let width = 2 * S + A + 2;
    let mut out = Vec::new();
    let mut header_seen = false;
    for (i, line) in input.lines().enumerate() {
        let n = i + 1;
        let line = line.map_err(|e| FileError {
            line: n,
            column: 0,
            message: format!("cannot read: {e}"),
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let cols = split(&line);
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
        if !header_seen {
            header_seen = true;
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
            continue;
        }
        out.push(row::<S, A>(&cols, n, low, high)?);
    }
    if out.is_empty() {
        return Err(FileError {
            line: 0,
            column: 0,
            message: "no transitions in the file".into(),
        });
    }
    Ok(out)
}

/// One data line `n` of `width = 2 S + A + 2` columns as a transition, every value checked.
fn row<const S: usize, const A: usize>(
    cols: &[&str],
    n: usize,
    low: &[f64; A],
    high: &[f64; A],
) -> Result<Transition<S, A>, FileError> {
    let width = 2 * S + A + 2;
    let mut v = vec![0.0; width];
    for (c, text) in cols.iter().enumerate() {
        let x: f64 = text.parse().map_err(|_| FileError {
            line: n,
            column: c + 1,
            message: format!("'{text}' is not a number"),
        })?;
        if !x.is_finite() {
            return Err(FileError {
                line: n,
                column: c + 1,
                message: format!("'{text}' is not finite"),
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
                column: S + k + 1,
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
            column: width,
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
        let ws = "s0 s1 a r n0 n1 term\n0 1 2 -1 0.5 1.5 0\n";
        assert_eq!(read2(ws).unwrap()[0].a, [2.0]);
    }

    #[test]
    fn every_problem_names_its_line_and_column() {
        let h = "s0,s1,a0,r,n0,n1,terminal\n";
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
        ];
        for (text, want) in cases {
            let e = read2(&text).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e:?} should start with {want:?}");
        }
    }
}
