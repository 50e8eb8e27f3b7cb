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
/// never lost or left half-written: the temporary file is created exclusively under a
/// random name beside `path` ([`write_exclusive`]: nothing planted there is followed or
/// written through), written, synced and renamed over `path`. On any error it is removed and
/// `path` is as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let cannot =
        |e: std::io::Error| CliError::other(format!("cannot write {}: {e}", path.display()));
    let tmp = write_temp(path, bytes, 0o666).map_err(cannot)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        cannot(e)
    })?;
    sync_parent(path);
    Ok(())
}

/// Writes `bytes` as a new file `path` that is never replaced: if anything is at `path`
/// (a file, a folder, a symlink, dangling or not) it is bad input and left as it is. The
/// bytes go to a temporary file first ([`write_atomic`]), which is then hard-linked to
/// `path` (the link fails if `path` exists, so no check can be raced), so `path` appears
/// complete. `secret`: the file has mode 0600 on Unix from its creation, whatever the umask.
pub fn write_new(path: &Path, bytes: &[u8], secret: bool) -> Result<(), CliError> {
    let cannot =
        |e: std::io::Error| CliError::other(format!("cannot write {}: {e}", path.display()));
    let exists = || {
        CliError::input(format!(
            "{} exists: it is never overwritten (remove it first)",
            path.display()
        ))
    };
    let mode = if secret { 0o600 } else { 0o666 };
    let tmp = write_temp(path, bytes, mode).map_err(cannot)?;
    let linked = std::fs::hard_link(&tmp, path);
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => return Err(exists()),
        // No hard links on this file system: create `path` itself exclusively (still never
        // replacing anything, still with `mode` from the first byte).
        Err(_) => write_exclusive(path, bytes, mode).map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => exists(),
            _ => cannot(e),
        })?,
    }
    sync_parent(path);
    Ok(())
}

/// Writes `bytes` to a new temporary file beside `path`, `.NAME.RANDOM.tmp` ([`write_exclusive`]),
/// and returns its path. A name that is taken (by chance or planted) is never opened: another
/// random name is tried.
fn write_temp(path: &Path, bytes: &[u8], mode: u32) -> std::io::Result<std::path::PathBuf> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name: String = path
        .file_name()
        .map(|n| n.to_string_lossy().chars().take(64).collect())
        .unwrap_or_else(|| "out".into());
    for _ in 0..16 {
        let tmp = dir.join(format!(".{name}.{:016x}.tmp", rand::random::<u64>()));
        match write_exclusive(&tmp, bytes, mode) {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            r => return r.map(|()| tmp),
        }
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        "no free name for a temporary file",
    ))
}

/// Creates `path`, which must not exist, with `mode` (Unix, less the umask) and writes and
/// syncs `bytes`; on a failure after creating it, removes it. The open is `O_CREAT | O_EXCL`
/// (`create_new`), which fails on anything already at `path`, a symlink included, dangling
/// or not: it never follows a symlink at the last component (POSIX `open`), so no `O_NOFOLLOW`
/// is needed on top of it.
fn write_exclusive(path: &Path, bytes: &[u8], mode: u32) -> std::io::Result<()> {
    use std::io::Write;
    let mut file = open_exclusive(path, mode)?;
    let written = file.write_all(bytes).and_then(|()| file.sync_all());
    if written.is_err() {
        drop(file);
        let _ = std::fs::remove_file(path);
    }
    written
}

/// Opens a new file `path` for writing, exclusively, with `mode` from its creation on Unix.
fn open_exclusive(path: &Path, mode: u32) -> std::io::Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(mode);
    }
    #[cfg(not(unix))]
    let _ = mode;
    options.open(path)
}

/// Syncs the folder holding `path`, so a rename or link survives a crash (best effort: not
/// every platform or file system can sync a folder).
fn sync_parent(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Reads at most `limit` bytes of the file `path`: a longer file, a stream or a device
/// (`/dev/zero`) is bad input after `limit + 1` bytes, never read whole. `what` names what
/// the file should be in that message.
pub fn read_at_most(path: &Path, limit: usize, what: &str) -> Result<Vec<u8>, CliError> {
    use std::io::Read;
    let cannot =
        |e: std::io::Error| CliError::input(format!("cannot read {}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::new();
    file.take(limit as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() > limit {
        return Err(CliError::input(format!(
            "{}: more than {limit} bytes: not {what}",
            path.display()
        )));
    }
    Ok(bytes)
}

/// The snapshot bytes of `policy`, or bad input naming `what` it is (a user's kernel or
/// snapshot can make a policy no valid snapshot holds).
pub fn snapshot_bytes<const S: usize, const A: usize>(
    policy: &crate::policy::LawerPolicy<S, A>,
    what: &str,
) -> Result<Vec<u8>, CliError> {
    policy
        .try_snapshot()
        .map_err(|e| CliError::input(format!("{what} has no valid snapshot: {e}")))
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
    let limit = lawer_shared::snapshot::MAX_SNAPSHOT_LEN;
    read_at_most(path, limit, "a lawer snapshot (the format's maximum)")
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

/// Value parser: a finite number of at least 0, below 1 (a fraction or a small angle).
pub fn non_negative(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && (0.0..1.0).contains(&x) => Ok(x),
        _ => Err(format!("'{text}' is not a number in [0, 1)")),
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

    fn fresh(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("lawer-plumbing-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn atomic_writes_replace_the_target_or_leave_it_as_it_was() {
        let d = fresh("atomic");
        let out = d.join("out");
        write_atomic(&out, b"one").unwrap();
        write_atomic(&out, b"two").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"two");
        // A folder in the way: an error, the folder and its file as they were, nothing left.
        let dir = d.join("dir");
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("f"), "kept").unwrap();
        assert_eq!(write_atomic(&dir, b"x").unwrap_err().code, 1);
        assert_eq!(std::fs::read_to_string(dir.join("f")).unwrap(), "kept");
        // A folder that does not exist: an error, nothing made.
        assert!(write_atomic(&d.join("no/such"), b"x").is_err());
        assert_eq!(entries(&d), ["dir", "out"]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[cfg(unix)]
    #[test]
    fn exclusive_files_never_follow_a_symlink_and_secrets_are_0600_from_creation() {
        use std::os::unix::fs::PermissionsExt;
        let d = fresh("exclusive");
        let victim = d.join("victim");
        std::fs::write(&victim, "theirs").unwrap();
        let link = d.join("link");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        let e = write_exclusive(&link, b"secret", 0o600).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "theirs");
        let dangling = d.join("dangling");
        std::os::unix::fs::symlink(d.join("nowhere"), &dangling).unwrap();
        assert!(write_exclusive(&dangling, b"secret", 0o600).is_err());
        assert!(!d.join("nowhere").exists());
        // The mode is the file's from its creation, before a byte is written.
        let key = d.join("key");
        let file = open_exclusive(&key, 0o600).unwrap();
        assert_eq!(file.metadata().unwrap().permissions().mode() & 0o777, 0o600);
        drop(file);
        std::fs::remove_file(&key).unwrap();
        // A new file never replaces anything: a file, a symlink (dangling or not).
        write_new(&key, b"first", true).unwrap();
        assert_eq!(
            std::fs::metadata(&key).unwrap().permissions().mode() & 0o777,
            0o600
        );
        for taken in [&key, &link, &dangling] {
            let before = std::fs::symlink_metadata(taken).unwrap();
            let e = write_new(taken, b"second", true).unwrap_err();
            assert_eq!(e.code, 2, "{e}");
            assert!(e.message.contains("never overwritten"), "{e}");
            let after = std::fs::symlink_metadata(taken).unwrap();
            assert_eq!(before.file_type(), after.file_type());
        }
        assert_eq!(std::fs::read(&key).unwrap(), b"first");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "theirs");
        assert_eq!(entries(&d), ["dangling", "key", "link", "victim"]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn bounded_reads_stop_past_their_limit() {
        let d = fresh("bounded");
        let f = d.join("f");
        std::fs::write(&f, [b'a'; 10]).unwrap();
        assert_eq!(read_at_most(&f, 10, "x").unwrap().len(), 10);
        let e = read_at_most(&f, 9, "a key file").unwrap_err();
        assert!(
            e.code == 2 && e.message.contains("more than 9 bytes: not a key file"),
            "{e}"
        );
        #[cfg(unix)]
        assert!(read_at_most(Path::new("/dev/zero"), 256, "a key file").is_err());
        let _ = std::fs::remove_dir_all(&d);
    }
}
