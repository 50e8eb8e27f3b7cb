//! `lawer keygen`: a new Ed25519 signing key (KEY, secret, mode 0600 on Unix from its
//! first byte) and its public key (KEY.pub, for `lawer verify` and the firmware). Neither
//! ever replaces anything ([`write_new`]: the check and the write are one step, so no other
//! process can slip a file or a symlink in between).

use super::plumbing::{write_new, CliError};
use crate::signing;
use serde_json::json;
use std::path::PathBuf;

/// `lawer keygen --out KEY`.
#[derive(clap::Args, Debug)]
pub struct KeygenArgs {
    /// The secret key file to write (KEY.pub is written beside it); an existing file is
    /// never overwritten.
    #[arg(long)]
    pub out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer keygen`.
pub fn run(args: KeygenArgs) -> Result<(), CliError> {
    let public = PathBuf::from(format!("{}.pub", args.out.display()));
    // A friendly early refusal (no key is generated); `write_new` is what guarantees it.
    // `symlink_metadata`: a dangling symlink is something at the name too.
    for p in [&args.out, &public] {
        if std::fs::symlink_metadata(p).is_ok() {
            return Err(CliError::input(format!(
                "{} exists: a key is never overwritten (remove it first)",
                p.display()
            )));
        }
    }
    let key = signing::generate();
    let secret = format!("{}\n", signing::to_hex(&key.to_bytes()));
    write_new(&args.out, secret.as_bytes(), true)?;
    let pub_hex = signing::to_hex(&signing::public_key(&key));
    if let Err(e) = write_new(&public, format!("{pub_hex}\n").as_bytes(), false) {
        // No secret without its public key: the one just written goes.
        let _ = std::fs::remove_file(&args.out);
        return Err(e);
    }
    if args.json {
        let out = json!({ "key": args.out.display().to_string(),
            "public_key_file": public.display().to_string(), "public_key": pub_hex });
        say!("{out}");
    } else {
        say!(
            "wrote {} (secret) and {} (public key {pub_hex})",
            args.out.display(),
            public.display()
        );
    }
    Ok(())
}
