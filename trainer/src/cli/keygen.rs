//! `lawer keygen`: a new Ed25519 signing key (KEY, secret, mode 0600 on Unix) and its public
//! key (KEY.pub, for `lawer verify` and the firmware).

use super::plumbing::{write_atomic, CliError};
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
    for p in [&args.out, &public] {
        if p.exists() {
            return Err(CliError::input(format!(
                "{} exists: a key is never overwritten (remove it first)",
                p.display()
            )));
        }
    }
    let key = signing::generate();
    let secret = format!("{}\n", signing::to_hex(&key.to_bytes()));
    write_atomic(&args.out, secret.as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&args.out, std::fs::Permissions::from_mode(0o600))
            .map_err(|e| CliError::other(format!("{}: {e}", args.out.display())))?;
    }
    let pub_hex = signing::to_hex(&signing::public_key(&key));
    write_atomic(&public, format!("{pub_hex}\n").as_bytes())?;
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
