//! Security review, issue 36: files are written through exclusive temporary files that no
//! one else can plant or read, a secret key is 0600 from its first byte and never replaces
//! anything, and every input read is bounded (CSV lines, key files, `.npz` members), with
//! errors that echo at most a short piece of the input. `run` refuses a snapshot of another
//! task unless `--any-task` is given.
//!
//! The crafted inputs run under a 2 GiB address-space limit and a wall-clock limit, so that
//! a reader that is not bounded fails here (aborts or times out) instead of eating the
//! machine.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{fixture, lawer, tmpdir};

const BIN: &str = env!("CARGO_BIN_EXE_lawer");
/// What a crafted input may take: address space (KiB, for `ulimit -v`) and wall time.
const MEMORY_KIB: u64 = 2 * 1024 * 1024;
const WALL: Duration = Duration::from_secs(20);

/// Runs `lawer args` under [`MEMORY_KIB`] of address space and [`WALL`] of time (killed past
/// it); returns its output and how long it ran.
fn limited(args: &[&str]) -> (Output, Duration) {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_KIB}; exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run lawer");
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > WALL {
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let took = start.elapsed();
    let output = Output {
        status,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    };
    (output, took)
}

/// Exit 2 with one short line mentioning `needle`, within a few seconds.
fn refused(args: &[&str], needle: &str) -> String {
    let (out, took) = limited(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let shown: String = err.chars().take(600).collect();
    assert_eq!(out.status.code(), Some(2), "{:?}: {shown}", out.status);
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {shown}");
    assert!(err.len() < 500, "a short message, not the input: {shown}");
    assert!(err.contains(needle), "{shown} should mention {needle}");
    assert!(
        !err.contains("out of memory"),
        "refused only when memory ran out: {shown}"
    );
    assert!(took < Duration::from_secs(10), "took {took:?}");
    err
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[cfg(unix)]
fn mode(p: &Path) -> u32 {
    use std::os::unix::fs::PermissionsExt;
    std::fs::symlink_metadata(p).unwrap().permissions().mode() & 0o777
}

/// The pids the next few processes will get (Linux hands them out in order).
fn next_pids() -> std::ops::Range<u32> {
    let last: u32 = std::fs::read_to_string("/proc/sys/kernel/ns_last_pid")
        .ok()
        .and_then(|t| t.trim().parse().ok())
        .unwrap_or(0);
    last + 1..last + 400
}

/// Plants, for each of the next pids, a symlink at `dir/.NAME.PID.tmp` (the old, predictable
/// temporary name of `NAME`) pointing at `victim`.
#[cfg(unix)]
fn plant(dir: &Path, names: &[&str], victim: &Path) -> Vec<PathBuf> {
    let mut planted = Vec::new();
    for pid in next_pids() {
        for name in names {
            let link = dir.join(format!(".{name}.{pid}.tmp"));
            std::os::unix::fs::symlink(victim, &link).unwrap();
            planted.push(link);
        }
    }
    planted
}

/// The entries of `dir` that are not in `known`.
fn others(dir: &Path, known: &[PathBuf]) -> Vec<String> {
    let mut found: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !known.contains(p))
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    found.sort();
    found
}

#[cfg(unix)]
#[test]
fn a_symlink_planted_at_a_temporary_name_is_never_followed() {
    let dir = tmpdir("plant");
    let victim = dir.join("victim");
    std::fs::write(&victim, "the attacker's file\n").unwrap();
    let key = dir.join("key");
    let planted = plant(&dir, &["key", "key.pub"], &victim);
    let out = lawer(&["keygen", "--out", s(&key)]);
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        std::fs::read_to_string(&victim).unwrap(),
        "the attacker's file\n",
        "the secret key went through a planted symlink"
    );
    assert!(!std::fs::symlink_metadata(&key).unwrap().is_symlink());
    assert_eq!(std::fs::read_to_string(&key).unwrap().trim().len(), 64);
    assert_eq!(mode(&key), 0o600);
    // An ordinary write (sign --out) does not follow one either.
    let signed = dir.join("signed.lawer");
    let more = plant(&dir, &["signed.lawer"], &victim);
    let out = lawer(&[
        "sign",
        &fixture("pendulum.lawer"),
        "--key",
        s(&key),
        "--out",
        s(&signed),
    ]);
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        std::fs::read_to_string(&victim).unwrap(),
        "the attacker's file\n",
        "the signed snapshot went through a planted symlink"
    );
    assert!(!std::fs::symlink_metadata(&signed).unwrap().is_symlink());
    // Nothing is left behind but the planted links (still links, to the same file).
    let known: Vec<PathBuf> = planted.iter().chain(&more).cloned().collect();
    for link in &known {
        assert_eq!(std::fs::read_link(link).unwrap(), victim);
    }
    let expect = ["key", "key.pub", "signed.lawer", "victim"];
    assert_eq!(others(&dir, &known), expect);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Under a permissive umask, a poller watching the folder never sees a secret (the key or its
/// temporary file) that the group or others could read.
#[cfg(unix)]
#[test]
fn a_secret_key_is_never_readable_by_others_even_for_a_moment() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let dir = tmpdir("umask");
    let done = Arc::new(AtomicBool::new(false));
    let poller = {
        let (dir, done) = (dir.clone(), done.clone());
        std::thread::spawn(move || {
            use std::os::unix::fs::PermissionsExt;
            let mut seen = Vec::new();
            while !done.load(Ordering::Relaxed) {
                for e in std::fs::read_dir(&dir).unwrap().flatten() {
                    let name = e.file_name().to_string_lossy().into_owned();
                    if name.contains("pub") {
                        continue;
                    }
                    if let Ok(m) = e.metadata() {
                        if m.permissions().mode() & 0o077 != 0 {
                            seen.push(format!("{name} {:o}", m.permissions().mode()));
                        }
                    }
                }
            }
            seen
        })
    };
    for k in 0..150 {
        let key = dir.join(format!("k{k}"));
        let out = Command::new("sh")
            .arg("-c")
            .arg(format!("umask 000; exec \"$0\" keygen --out {}", s(&key)))
            .arg(BIN)
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        assert_eq!(mode(&key), 0o600);
    }
    done.store(true, Ordering::Relaxed);
    let seen = poller.join().unwrap();
    assert!(seen.is_empty(), "readable by others: {seen:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn an_existing_key_or_anything_at_its_name_is_never_replaced() {
    let dir = tmpdir("existing");
    let key = dir.join("key");
    // A file: refused, unchanged, no public key written.
    std::fs::write(&key, "mine\n").unwrap();
    refused(&["keygen", "--out", s(&key)], "never overwritten");
    assert_eq!(std::fs::read_to_string(&key).unwrap(), "mine\n");
    assert!(!dir.join("key.pub").exists());
    // A dangling symlink: refused, and still the same link.
    let link = dir.join("link");
    std::os::unix::fs::symlink(dir.join("nowhere"), &link).unwrap();
    refused(&["keygen", "--out", s(&link)], "never overwritten");
    assert_eq!(std::fs::read_link(&link).unwrap(), dir.join("nowhere"));
    assert!(!dir.join("nowhere").exists() && !dir.join("link.pub").exists());
    // Only KEY.pub exists: refused, and no secret is left without its public key.
    let lone = dir.join("lone");
    std::fs::write(dir.join("lone.pub"), "theirs\n").unwrap();
    refused(&["keygen", "--out", s(&lone)], "never overwritten");
    assert!(!lone.exists());
    assert_eq!(
        std::fs::read_to_string(dir.join("lone.pub")).unwrap(),
        "theirs\n"
    );
    let expect = ["key", "link", "lone.pub"];
    assert_eq!(others(&dir, &[]), expect, "no temporary file is left");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_write_that_fails_keeps_what_was_there() {
    let dir = tmpdir("failed-write");
    let key = dir.join("key");
    assert!(lawer(&["keygen", "--out", s(&key)]).status.success());
    // The output path is a folder holding a file: the rename over it fails.
    let target = dir.join("out.lawer");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("inside"), "kept\n").unwrap();
    let out = lawer(&[
        "sign",
        &fixture("pendulum.lawer"),
        "--key",
        s(&key),
        "--out",
        s(&target),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{out:?}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(target.is_dir());
    assert_eq!(
        std::fs::read_to_string(target.join("inside")).unwrap(),
        "kept\n"
    );
    let expect = ["key", "key.pub", "out.lawer"];
    assert_eq!(others(&dir, &[]), expect, "no temporary file is left");
    let _ = std::fs::remove_dir_all(&dir);
}

fn fit_check(data: &Path) -> Vec<String> {
    ["fit", "--data", s(data), "--task", "pendulum", "--check"]
        .map(String::from)
        .to_vec()
}

fn refused_fit(data: &Path, needle: &str) -> String {
    let args = fit_check(data);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    refused(&args, needle)
}

#[test]
fn fit_on_an_endless_line_stops_at_the_line_limit() {
    refused_fit(Path::new("/dev/zero"), "line 1");
    let dir = tmpdir("long-lines");
    // A 2 MB header line.
    let long = dir.join("long-header.csv");
    std::fs::write(&long, "s0,".repeat(700_000) + "\n1,2\n").unwrap();
    let e = refused_fit(&long, "line 1");
    assert!(e.contains("longer than"), "{e}");
    // A data line past the limit names its line.
    let csv = std::fs::read_to_string(fixture("batch/pendulum-600.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    lines[5] = format!("{},{}", "1".repeat(3 << 20), lines[5]);
    let far = dir.join("long-row.csv");
    std::fs::write(&far, lines.join("\n")).unwrap();
    refused_fit(&far, "line 6");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_echo_only_a_short_piece_of_the_input() {
    let dir = tmpdir("echo");
    // A header under the line limit naming 100 000 columns.
    let wide = dir.join("wide.csv");
    let header: Vec<String> = (0..100_000).map(|k| format!("c{k}")).collect();
    std::fs::write(&wide, header.join(",") + "\n").unwrap();
    refused_fit(&wide, "the header does not name the expected columns");
    // A 500 KB field.
    let csv = std::fs::read_to_string(fixture("batch/pendulum-600.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    lines[3] = format!("{},1,2,3,4,5,0", "x".repeat(500_000));
    let field = dir.join("field.csv");
    std::fs::write(&field, lines.join("\n")).unwrap();
    let e = refused_fit(&field, "line 4, column 1");
    assert!(e.contains("xxx") && e.contains('…'), "{e}");
    // Bytes that are not text.
    let binary = dir.join("binary.csv");
    std::fs::write(&binary, b"s0,s1\xff\xfe\n").unwrap();
    refused_fit(&binary, "line 1");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_csv_with_a_byte_order_mark_reads_like_one_without() {
    let dir = tmpdir("bom");
    let csv = std::fs::read(fixture("batch/pendulum-600.csv")).unwrap();
    let bom = dir.join("bom.csv");
    std::fs::write(&bom, [b"\xef\xbb\xbf".as_slice(), &csv].concat()).unwrap();
    let args = fit_check(&bom);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (out, _) = limited(&[args.as_slice(), &["--json"]].concat());
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["transitions"], 600);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn key_files_are_read_only_up_to_a_few_hundred_bytes() {
    let dir = tmpdir("key-read");
    let snapshot = fixture("pendulum.lawer");
    let out = dir.join("signed.lawer");
    refused(
        &["sign", &snapshot, "--key", "/dev/zero", "--out", s(&out)],
        "/dev/zero",
    );
    refused(
        &["verify", &snapshot, "--public-key", "/dev/zero"],
        "/dev/zero",
    );
    let big = dir.join("big.key");
    std::fs::write(&big, "ab".repeat(5_000_000)).unwrap();
    refused(
        &["sign", &snapshot, "--key", s(&big), "--out", s(&out)],
        "not a lawer key file",
    );
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- npz archives ---------------------------------------------------------------------

/// An `.npy` header (version 1) for `descr` and `shape`, padded as numpy pads it.
fn npy_header(descr: &str, shape: &str) -> Vec<u8> {
    let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out
}

/// A raw deflate stream of `head` then `mib` MiB of zeros, made in a moment: one compressed
/// MiB of zeros (sync-flushed, so it stands alone) repeated.
fn deflate_zeros(head: &[u8], mib: usize) -> Vec<u8> {
    use flate2::{Compress, Compression, FlushCompress};
    let mut c = Compress::new(Compression::best(), false);
    let mut first = Vec::with_capacity(1 << 16);
    c.compress_vec(head, &mut first, FlushCompress::Sync)
        .unwrap();
    let zeros = vec![0u8; 1 << 20];
    let mut block = Vec::with_capacity(1 << 16);
    let mut fresh = Compress::new(Compression::best(), false);
    fresh
        .compress_vec(&zeros, &mut block, FlushCompress::Sync)
        .unwrap();
    assert!(block.ends_with(&[0, 0, 0xff, 0xff]) && block.len() < 1 << 16);
    let mut out = first;
    for _ in 0..mib {
        out.extend_from_slice(&block);
    }
    // A final, empty fixed-Huffman block.
    out.extend_from_slice(&[0x03, 0x00]);
    out
}

/// A zip archive of deflated members `(name, compressed bytes, declared size, crc)`.
fn zip(members: &[(&str, Vec<u8>, u32, u32)]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, data, size, crc) in members {
        let local = out.len() as u32;
        let fields = |v: &mut Vec<u8>| {
            v.extend_from_slice(&20u16.to_le_bytes()); // version needed
            v.extend_from_slice(&0u16.to_le_bytes()); // flags
            v.extend_from_slice(&8u16.to_le_bytes()); // deflate
            v.extend_from_slice(&[0; 4]); // time, date
            v.extend_from_slice(&crc.to_le_bytes());
            v.extend_from_slice(&(data.len() as u32).to_le_bytes());
            v.extend_from_slice(&size.to_le_bytes());
            v.extend_from_slice(&(name.len() as u16).to_le_bytes());
            v.extend_from_slice(&0u16.to_le_bytes()); // extra
        };
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        fields(&mut out);
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(data);
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes()); // made by
        fields(&mut central);
        central.extend_from_slice(&[0; 6]); // comment, disk, internal attributes
        central.extend_from_slice(&[0; 4]); // external attributes
        central.extend_from_slice(&local.to_le_bytes());
        central.extend_from_slice(name.as_bytes());
    }
    let at = out.len() as u32;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&[0; 4]);
    let n = members.len() as u16;
    out.extend_from_slice(&n.to_le_bytes());
    out.extend_from_slice(&n.to_le_bytes());
    out.extend_from_slice(&(central.len() as u32).to_le_bytes());
    out.extend_from_slice(&at.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out
}

/// A member `name.npy` of `descr` and `shape` whose stream holds the header and `mib` MiB of
/// zeros, declaring `body` bytes of data after the header (with the CRC of those bytes).
fn member(
    name: &str,
    descr: &str,
    shape: &str,
    mib: usize,
    body: u64,
) -> (String, Vec<u8>, u32, u32) {
    let head = npy_header(descr, shape);
    let size = u32::try_from(head.len() as u64 + body).unwrap();
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let mut digest = crc.digest();
    digest.update(&head);
    let zeros = vec![0u8; 1 << 20];
    let mut left = body;
    while left > 0 {
        let n = left.min(zeros.len() as u64) as usize;
        digest.update(&zeros[..n]);
        left -= n as u64;
    }
    (
        format!("{name}.npy"),
        deflate_zeros(&head, mib),
        size,
        digest.finalize(),
    )
}

fn write_npz(dir: &Path, file: &str, members: &[(String, Vec<u8>, u32, u32)]) -> PathBuf {
    let members: Vec<(&str, Vec<u8>, u32, u32)> = members
        .iter()
        .map(|(n, d, s, c)| (n.as_str(), d.clone(), *s, *c))
        .collect();
    let path = dir.join(file);
    std::fs::write(&path, zip(&members)).unwrap();
    path
}

#[test]
fn an_npz_member_is_inflated_only_up_to_what_it_declares_and_a_bounded_size() {
    let dir = tmpdir("npz-bombs");
    // 300 MB of bool terminals from a 300 KB archive: the declared size is over the limit.
    let bomb = write_npz(
        &dir,
        "bomb.npz",
        &[member(
            "terminals",
            "|b1",
            &format!("({},)", 286 << 20),
            286,
            286 << 20,
        )],
    );
    assert!(std::fs::metadata(&bomb).unwrap().len() < 1_000_000);
    let e = refused_fit(&bomb, "terminals");
    assert!(e.contains("MiB"), "{e}");
    // 200 MB of bytes (under the byte limit) that would be 1.6 GB of values.
    let rows = 191 << 19;
    let values = write_npz(
        &dir,
        "values.npz",
        &[member(
            "observations",
            "|u1",
            &format!("({rows}, 2)"),
            191,
            191 << 20,
        )],
    );
    refused_fit(&values, "observations");
    // A member that declares 80 bytes of data but inflates to 100 MiB.
    let lie = write_npz(
        &dir,
        "lie.npz",
        &[member("rewards", "<f8", "(10,)", 100, 80)],
    );
    let e = refused_fit(&lie, "rewards");
    assert!(e.contains("more than"), "{e}");
    // An .npy header whose shape needs more bytes than the zip entry declares.
    let shape = write_npz(
        &dir,
        "shape.npz",
        &[member("actions", "<f8", "(1000000000,)", 1, 80)],
    );
    refused_fit(&shape, "actions");
    // A file past the archive limit is refused before it is read whole.
    let huge = dir.join("huge.npz");
    let f = std::fs::File::create(&huge).unwrap();
    use std::io::Write;
    (&f).write_all(b"PK\x03\x04").unwrap();
    f.set_len(3 << 30).unwrap();
    drop(f);
    refused_fit(&huge, "MiB");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- run: the snapshot's task ---------------------------------------------------------

#[test]
fn run_refuses_a_snapshot_of_another_task_unless_told_any_task() {
    let pendulum = fixture("pendulum.lawer");
    // Same dims, another task.
    let e = refused(
        &["run", &pendulum, "--task", "pendulum-c2-0.025"],
        "--any-task",
    );
    assert!(e.contains("pendulum"), "{e}");
    let (out, _) = limited(&[
        "run",
        &pendulum,
        "--task",
        "pendulum-c2-0.025",
        "--any-task",
        "--steps",
        "5",
        "--json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let warning = String::from_utf8_lossy(&out.stderr);
    assert!(warning.contains("warning"), "{warning}");
    // A custom snapshot on a built-in plant.
    let dir = tmpdir("run-task");
    let fit = lawer(&[
        "fit",
        "--data",
        &fixture("batch/pendulum-600.csv"),
        "--state-dims",
        "2",
        "--action-bounds",
        "-5:5",
        "--angle-dims",
        "0",
        "--bandwidth",
        "1,1,1",
        "--iterations",
        "3",
        "--out",
        s(&dir),
    ]);
    assert!(fit.status.success(), "{fit:?}");
    let custom = dir.join("policy.lawer");
    refused(&["run", s(&custom), "--task", "pendulum"], "custom");
    let (out, _) = limited(&[
        "run",
        s(&custom),
        "--task",
        "pendulum",
        "--any-task",
        "--steps",
        "5",
    ]);
    assert!(out.status.success(), "{out:?}");
    // The matching task flies without a word on stderr.
    let (out, _) = limited(&["run", &pendulum, "--task", "pendulum", "--steps", "5"]);
    assert!(out.status.success() && out.stderr.is_empty(), "{out:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Found by the re-review: numpy reads the last of two members of one name, lawer read the
/// first; an archive with a repeated name is refused.
#[test]
fn an_npz_with_two_members_of_one_name_is_refused() {
    let dir = tmpdir("npz-duplicates");
    let one = member("rewards", "<f8", "(4,)", 0, 32);
    let path = write_npz(&dir, "dup.npz", &[one.clone(), one]);
    let p = path.display().to_string();
    let err = refused(
        &["fit", "--data", &p, "--task", "pendulum", "--check"],
        "two members named",
    );
    assert!(err.contains("rewards"), "{err}");
}
