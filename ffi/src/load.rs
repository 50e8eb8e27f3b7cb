//! Loading: the checks of a load in the order `lawer.h` states (pointers, length, overlap,
//! then the snapshot's bytes: frame, signature, policy), and the write of the slot, which
//! only a load that passed them all makes.

use crate::checks::{disjoint, span};
use crate::codes::{snapshot_code, E_DECODE, E_NULL, E_TOO_LARGE, OK};
use crate::policy::AnyPolicy;
use crate::storage::{check, storage_ok, Slot, MAGIC};
use lawer_shared::snapshot::{self, PUBLIC_KEY_LEN};

/// # Safety
/// As [`crate::lawer_load_signed`]; `public_key` is the key or, for an unsigned load, `None`.
pub(crate) unsafe fn load(
    storage: *mut u8,
    storage_len: usize,
    snapshot: *const u8,
    len: usize,
    public_key: Option<*const u8>,
) -> i32 {
    let address = match storage_ok(storage, storage_len) {
        Ok(a) => a,
        Err(code) => return code,
    };
    let slot = storage as *mut Slot;
    // A snapshot or key that shares a byte with the storage is refused before the storage
    // is written at all: those bytes are the caller's (lawer.h, "DETECTED"). A NULL or
    // oversized snapshot is left to the checks below, after the storage is marked unloaded.
    if !snapshot.is_null() && len <= snapshot::MAX_SNAPSHOT_LEN {
        let key = public_key.filter(|k| !k.is_null());
        let key_span = key.map_or((0, 0), |k| span(k, PUBLIC_KEY_LEN));
        if let Err(code) = disjoint(
            &[span(slot as *const Slot, 1)],
            &[span(snapshot, len), key_span],
        ) {
            return code;
        }
    }
    // SAFETY: the storage is non-null, aligned and at least a Slot long (checked); the magic
    // is cleared first, so a failed load, whatever its error, leaves the storage unloaded.
    // No reference to the snapshot or key exists yet.
    unsafe { core::ptr::addr_of_mut!((*slot).magic).write(0) };
    // SAFETY: the caller's guarantees; `slot` is the checked storage.
    match unsafe { load_checked(slot, address, snapshot, len, public_key) } {
        Ok(value) => {
            // SAFETY: as above; the storage is the caller's, not otherwise in use, and
            // shares no byte with the snapshot or key (checked).
            unsafe { slot.write(value) };
            OK
        }
        Err(code) => code,
    }
}

/// Every check of a load, in the order `lawer.h` states: pointers, length, overlap, then
/// the bytes. Returns the slot to write.
///
/// # Safety
/// As [`crate::lawer_load_signed`], and `slot` (at `address`) is the checked storage.
unsafe fn load_checked(
    slot: *mut Slot,
    address: usize,
    snapshot: *const u8,
    len: usize,
    public_key: Option<*const u8>,
) -> Result<Slot, i32> {
    if snapshot.is_null() || public_key.is_some_and(|k| k.is_null()) {
        return Err(E_NULL);
    }
    // Before any slice is made: a length past the format's maximum (or one that would run
    // past the end of the address space) is refused without reading a byte.
    if len > snapshot::MAX_SNAPSHOT_LEN || snapshot.addr().checked_add(len).is_none() {
        return Err(E_TOO_LARGE);
    }
    let storage = span(slot as *const Slot, 1);
    let key_span = public_key.map_or((0, 0), |k| span(k, PUBLIC_KEY_LEN));
    disjoint(&[storage], &[span(snapshot, len), key_span])?;
    // SAFETY: non-null, at most MAX_SNAPSHOT_LEN bytes not wrapping the address space, and
    // not overlapping the storage this call writes (checked); the caller guarantees `len`
    // readable bytes at `snapshot` that stay valid and unchanged while the storage is used
    // (lawer.h).
    let bytes: &'static [u8] = unsafe { core::slice::from_raw_parts(snapshot, len) };
    // Framed (CRC) once, verified once, decoded once.
    let frame = snapshot::frame(bytes).map_err(snapshot_code)?;
    #[cfg(feature = "signature")]
    if let Some(key) = public_key {
        // SAFETY: non-null, outside the storage (checked); the caller guarantees 32
        // readable bytes.
        let key = unsafe { &*(key as *const [u8; PUBLIC_KEY_LEN]) };
        lawer_runtime::signature::verify(&frame, key).map_err(snapshot_code)?;
    }
    // The payload's first bytes are the task, state and action dims (postcard writes a u8 as
    // one byte); the load below validates everything, those included.
    let dims = match frame.payload {
        [_, s, a, ..] => (*s as usize, *a as usize),
        _ => return Err(E_DECODE),
    };
    let policy = AnyPolicy::load(frame, dims.0, dims.1)?;
    let (s, a) = policy.get().shape();
    let shape = (s as u32) | (a as u32) << 8;
    let snapshot = snapshot.addr();
    Ok(Slot {
        magic: MAGIC,
        shape,
        snapshot,
        snapshot_len: len,
        check: check(address, shape, snapshot, len),
        policy,
    })
}
