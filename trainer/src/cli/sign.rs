//! `lawer sign`: a snapshot signed with an Ed25519 key from `lawer keygen` (to `--out`, or
//! in place with `--in-place`), and `lawer verify`: exit 0 if a snapshot is signed by a public key, 2 with the
//! reason if not.

use super::plumbing::{read_snapshot, write_atomic, CliError};
use crate::signing;
use lawer_shared::snapshot;
use serde_json::json;
use std::path::{Path, PathBuf};

/// `lawer sign SNAPSHOT --key KEY`.
#[derive(clap::Args, Debug)]
pub struct SignArgs {
    /// The snapshot file (signed or not; a signature is replaced).
    pub snapshot: PathBuf,
    /// The secret key file written by `lawer keygen`.
    #[arg(long)]
    pub key: PathBuf,
    /// Output file (never the input unless `--in-place` is given).
    #[arg(long, conflicts_with = "in_place")]
    pub out: Option<PathBuf>,
    /// Replace the snapshot itself with its signed copy (atomically).
    #[arg(long)]
    pub in_place: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `lawer verify SNAPSHOT --public-key KEY.pub`.
#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    /// The snapshot file.
    pub snapshot: PathBuf,
    /// The public key file (KEY.pub written by `lawer keygen`).
    #[arg(long = "public-key")]
    pub public_key: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn read_key(path: &Path) -> Result<[u8; 32], CliError> {
    // A key file is one line of 64 hex digits: 256 bytes leave room for spaces and line
    // ends, and a device (`/dev/zero`), a stream or a wrong file is refused after them.
    const MAX_KEY_FILE: usize = 256;
    let bytes = super::plumbing::read_at_most(path, MAX_KEY_FILE, "a lawer key file")?;
    let text = std::str::from_utf8(&bytes).map_err(|_| {
        CliError::input(format!(
            "{}: not a lawer key file (not text)",
            path.display()
        ))
    })?;
    signing::parse_key_file(text).map_err(|e| CliError::input(format!("{}: {e}", path.display())))
}

/// Runs `lawer sign`.
pub fn run_sign(args: SignArgs) -> Result<(), CliError> {
    let key = signing::from_seed(&read_key(&args.key)?);
    let out = match (args.out, args.in_place) {
        (Some(out), _) => out,
        (None, true) => args.snapshot.clone(),
        (None, false) => {
            return Err(CliError::input(
                "lawer sign: give --out FILE, or --in-place to replace the snapshot",
            ))
        }
    };
    if !args.in_place && same_file(&out, &args.snapshot) {
        return Err(CliError::input(format!(
            "{} is the input: the signed copy never replaces it unless --in-place is given",
            out.display()
        )));
    }
    let bytes = read_snapshot(&args.snapshot)?;
    // The whole snapshot must load before it is signed: a signature vouches for a policy.
    check_payload(&bytes)
        .map_err(|e| CliError::input(format!("{}: {e}", args.snapshot.display())))?;
    let signed = signing::sign(&bytes, &key).map_err(|e| CliError::input(e.to_string()))?;
    write_atomic(&out, &signed)?;
    let public = signing::to_hex(&signing::public_key(&key));
    if args.json {
        let o = json!({ "snapshot": out.display().to_string(), "bytes": signed.len(), "public_key": public });
        say!("{o}");
    } else {
        say!(
            "signed {} ({} bytes) with public key {public}",
            out.display(),
            signed.len()
        );
    }
    Ok(())
}

/// Runs `lawer verify`.
pub fn run_verify(args: VerifyArgs) -> Result<(), CliError> {
    let trusted = read_key(&args.public_key)?;
    let bytes = read_snapshot(&args.snapshot)?;
    let name = args.snapshot.display();
    let frame = snapshot::frame(&bytes).map_err(|e| CliError::input(format!("{name}: {e}")))?;
    lawer_runtime::signature::verify(&frame, &trusted)
        .and_then(|()| check_payload(&bytes))
        .map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let digest = signing::to_hex(&frame.content_digest());
    if args.json {
        say!(
            "{}",
            json!({ "snapshot": name.to_string(), "verified": true, "content_digest": digest })
        );
    } else {
        say!("{name}: signed by the trusted key, content digest {digest}");
    }
    Ok(())
}

/// Every check the runtime makes of `bytes` before it evaluates them: an `f32` snapshot with
/// its catch, or a fixed-point one.
fn check_payload(bytes: &[u8]) -> Result<(), snapshot::SnapshotError> {
    let frame = snapshot::frame(bytes)?;
    if frame.quantized {
        lawer_shared::quant::decode_frame(&frame).map(|_| ())
    } else {
        snapshot::decode_frame(&frame).map(|_| ())
    }
}

/// Whether `a` and `b` name the same existing file (the same path, or the same file through
/// links).
pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}
