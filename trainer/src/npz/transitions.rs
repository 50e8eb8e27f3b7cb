//! Transitions from an `.npz` archive: the five arrays of [`NPZ_ARRAYS`], read with the checks
//! of a transition file ([`crate::transitions_file`]).

use super::Array;
use crate::history::Transition;
use crate::transitions_file::{clip, FileError};

/// The arrays of an `.npz` file of transitions, by their d3rlpy/Minari names: `observations`
/// (`N x S`), `actions` (`N x A`), `rewards` (`N` or `N x 1`), `next_observations` (`N x S`)
/// and `terminals` (or Minari's `terminations`; `N` or `N x 1`, bool or 0/1). A 1-dim state or
/// action may be a flat array. Other arrays (`timeouts`, `infos`) are ignored.
pub const NPZ_ARRAYS: [&str; 5] = [
    "observations",
    "actions",
    "rewards",
    "next_observations",
    "terminals",
];

/// Reads the transitions of an `.npz` archive ([`NPZ_ARRAYS`], [`super`]) with the
/// checks of [`crate::transitions_file::read_columns`] (shapes, finiteness, action bounds, terminals in {0, 1}),
/// handing each to `sink`; returns how many there were. Errors name the array and the row.
pub fn read_npz<const S: usize, const A: usize>(
    bytes: &[u8],
    low: &[f64; A],
    high: &[f64; A],
    sink: impl FnMut(Transition<S, A>),
) -> Result<usize, FileError> {
    let arrays = super::parse(bytes).map_err(|e| FileError::whole(e.0))?;
    read_arrays(&arrays, low, high, sink)
}

/// [`read_npz`] on arrays already in memory (numpy's, from the Python face): the same
/// names, shapes and checks, hence the same transitions and the same errors.
pub fn read_arrays<const S: usize, const A: usize>(
    arrays: &[Array],
    low: &[f64; A],
    high: &[f64; A],
    mut sink: impl FnMut(Transition<S, A>),
) -> Result<usize, FileError> {
    let array = |names: &[&str], width: usize| npz_array(arrays, names, width);
    let obs = array(&["observations"], S)?;
    let actions = array(&["actions"], A)?;
    let rewards = array(&["rewards"], 1)?;
    let next = array(&["next_observations"], S)?;
    let terminals = array(&["terminals", "terminations"], 1)?;
    let n = obs.shape[0];
    for a in [actions, rewards, next, terminals] {
        if a.shape[0] != n {
            return Err(FileError::whole(format!(
                "{} has {} rows, observations has {n}",
                a.name, a.shape[0]
            )));
        }
    }
    let value = |a: &Array, i: usize, k: usize, width: usize| {
        let x = a.data[i * width + k];
        if x.is_finite() {
            Ok(x)
        } else {
            Err(FileError::whole(format!(
                "{}[{i}, {k}] = {x} is not finite",
                a.name
            )))
        }
    };
    for i in 0..n {
        let mut t = Transition {
            s: [0.0; S],
            a: [0.0; A],
            r: value(rewards, i, 0, 1)?,
            next: [0.0; S],
            terminal: false,
        };
        for k in 0..S {
            t.s[k] = value(obs, i, k, S)?;
            t.next[k] = value(next, i, k, S)?;
        }
        for k in 0..A {
            t.a[k] = value(actions, i, k, A)?;
            if t.a[k] < low[k] || t.a[k] > high[k] {
                return Err(FileError::whole(format!(
                    "actions[{i}, {k}] = {} is outside the bounds [{}, {}]",
                    t.a[k], low[k], high[k]
                )));
            }
        }
        let x = value(terminals, i, 0, 1)?;
        t.terminal = x == 1.0;
        if x != 0.0 && x != 1.0 {
            return Err(FileError::whole(format!(
                "{}[{i}] = {x}: a terminal must be 0 or 1",
                terminals.name
            )));
        }
        sink(t);
    }
    if n == 0 {
        return Err(FileError::whole("no transitions in the archive"));
    }
    Ok(n)
}

/// The first of `arrays` named one of `names`, checked to be `N x width` (or flat for
/// `width == 1`); or an error naming the arrays expected and found, or the shape.
fn npz_array<'a>(
    arrays: &'a [Array],
    names: &[&str],
    width: usize,
) -> Result<&'a Array, FileError> {
    let Some(a) = arrays.iter().find(|a| names.contains(&a.name.as_str())) else {
        let found: Vec<&str> = arrays.iter().map(|a| a.name.as_str()).collect();
        return Err(FileError::whole(format!(
            "the archive has no {} array: expected {} (d3rlpy/Minari names), found {}",
            names[0],
            NPZ_ARRAYS.join(","),
            clip(&found.join(","))
        )));
    };
    match a.shape.as_slice() {
        [_, w] if *w == width => Ok(a),
        [_] if width == 1 => Ok(a),
        s => Err(FileError::whole(format!(
            "{} has shape {}, expected (N, {width})",
            a.name,
            clip(&format!("{s:?}"))
        ))),
    }
}
