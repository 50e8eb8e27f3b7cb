//! What every subcommand shares: the error with its exit status, atomic writes, reading
//! snapshots, and the value parsers clap checks arguments with. Nothing outside `cli` uses it.

use crate::params::ParamsError;
use crate::tasks::{dispatch, dispatch_dims, DimsJob, TaskJob};
use lawer_shared::TaskId;
use std::fmt;
use std::path::Path;

/// A failure with its exit status: 2 for bad input, 1 for anything else.
#[derive(Debug)]
pub struct CliError {
    /// Exit status.
    pub code: i32,
    /// One-line message.
    pub message: String,
}

impl CliError {
    /// Bad input from the user: exit status 2.
    pub fn input(message: impl Into<String>) -> Self {
        CliError {
            code: 2,
            message: message.into(),
        }
    }
    /// An internal or I/O failure: exit status 1.
    pub fn other(message: impl Into<String>) -> Self {
        CliError {
            code: 1,
            message: message.into(),
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CliError {}

impl From<ParamsError> for CliError {
    fn from(e: ParamsError) -> Self {
        CliError::input(e.to_string())
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename, so an existing file is
/// never lost or left half-written.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            CliError::other(format!("cannot write {}: {e}", path.display()))
        })
}

/// Writes `value` as pretty JSON to `path` ([`write_atomic`]).
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| CliError::other(e.to_string()))?;
    write_atomic(path, text.as_bytes())
}

/// Creates an output folder (bad input when it cannot be made).
pub fn create_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::input(format!("cannot create {}: {e}", dir.display())))
}

/// Reads a snapshot file: at most the format's maximum size and one byte more, so a stream, a
/// device (`/dev/urandom`) or a huge file is refused after 16 MiB instead of read whole.
pub fn read_snapshot(path: &Path) -> Result<Vec<u8>, CliError> {
    use std::io::Read;
    let limit = lawer_shared::snapshot::MAX_SNAPSHOT_LEN;
    let cannot =
        |e: std::io::Error| CliError::input(format!("cannot read {}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::new();
    file.take(limit as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() > limit {
        return Err(CliError::input(format!(
            "{}: more than {limit} bytes, the snapshot format's maximum: not a lawer snapshot",
            path.display()
        )));
    }
    Ok(bytes)
}

/// Runs `job` on a built-in task ([`task`] never yields [`TaskId::Custom`]).
pub fn builtin<J: TaskJob<Output = Result<(), CliError>>>(
    id: TaskId,
    job: J,
) -> Result<(), CliError> {
    dispatch(id, job).unwrap_or_else(|_| {
        Err(CliError::input(format!(
            "'{}' has no built-in plant",
            id.name()
        )))
    })
}

/// Value parser: a built-in task by its command-line name.
pub fn task(name: &str) -> Result<TaskId, String> {
    TaskId::ALL
        .into_iter()
        .find(|t| t.name() == name)
        .ok_or_else(|| {
            let names: Vec<&str> = TaskId::ALL.iter().map(|t| t.name()).collect();
            format!("unknown task '{name}' (known: {})", names.join(", "))
        })
}

/// Value parser: a finite positive number.
pub fn positive(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("'{text}' is not a positive number")),
    }
}

/// Value parser: a count of at least 1.
pub fn at_least_one(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("'{text}' is not a whole number of at least 1")),
    }
}

/// Value parser: `I/N` with `0 <= I < N`.
pub fn shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("'{text}' is not I/N with 0 <= I < N");
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Value parser: one `LOW:HIGH` action bound with finite `LOW < HIGH`.
pub fn action_bound(pair: &str) -> Result<(f64, f64), String> {
    let bad = || format!("'{pair}' is not LOW:HIGH with finite LOW < HIGH");
    let (l, h) = pair.split_once(':').ok_or_else(bad)?;
    let l: f64 = l.trim().parse().map_err(|_| bad())?;
    let h: f64 = h.trim().parse().map_err(|_| bad())?;
    if !(l.is_finite() && h.is_finite() && l < h) {
        return Err(bad());
    }
    Ok((l, h))
}

/// The 0-based angle dims of a custom task: distinct and below `state_dims`.
pub fn angle_dims(dims: &[usize], state_dims: usize) -> Result<Vec<usize>, CliError> {
    let mut seen = Vec::new();
    for &k in dims {
        if k >= state_dims || seen.contains(&k) {
            return Err(CliError::input(format!(
                "--angle-dims: {k} is repeated or not below --state-dims {state_dims}"
            )));
        }
        seen.push(k);
    }
    Ok(seen)
}

/// Runs `job` for `s` state and `a` action dims, or says that this build has no code for them.
pub fn for_dims<J: DimsJob<Output = Result<(), CliError>>>(
    s: usize,
    a: usize,
    job: J,
) -> Result<(), CliError> {
    dispatch_dims(s, a, job).unwrap_or_else(|_| {
        Err(CliError::input(format!(
            "{s} state and {a} action dims are not supported by this build"
        )))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsers_accept_what_they_promise_and_name_what_they_refuse() {
        assert_eq!(task("acrobot"), Ok(TaskId::Acrobot));
        assert!(task("custom").unwrap_err().contains("known: pendulum"));
        assert_eq!(positive("0.5"), Ok(0.5));
        assert!(positive("0").is_err() && positive("inf").is_err() && positive("x").is_err());
        assert_eq!(at_least_one("3"), Ok(3));
        assert!(at_least_one("0").is_err());
        assert_eq!(shard("1/4"), Ok((1, 4)));
        assert!(shard("4/4").is_err() && shard("1").is_err());
        assert_eq!(action_bound("-2:2"), Ok((-2.0, 2.0)));
        assert!(action_bound("2:-2").is_err());
        assert_eq!(angle_dims(&[0, 2], 3).unwrap(), vec![0, 2]);
        assert!(angle_dims(&[0, 0], 3).is_err() && angle_dims(&[3], 3).is_err());
    }
}
