//! `lawer-ffi`: the runtime for firmware written in C (`include/lawer.h`), one handle-based
//! API for every policy shape `lawer fit` makes (1 to 6 state dims, 1 to 3 action dims).
//!
//! The caller owns the storage: it asks for [`lawer_storage_size`] and
//! [`lawer_storage_align`], hands a buffer and its length to [`lawer_load`] (or
//! [`lawer_load_signed`], which accepts only a snapshot signed by a given key) with the
//! snapshot bytes (an `f32` snapshot or a fixed-point one from `lawer compact --quantize`,
//! whichever its header says), reads the shape with [`lawer_shape`], and evaluates with
//! [`lawer_evaluate`], passing the lengths of its state and action arrays. The policy reads
//! the snapshot bytes in place, so they must stay valid and unchanged while the storage is
//! used. The misuse the library detects is an error code, checked on addresses and lengths
//! as integers before any slice is made or any byte read: a NULL pointer, storage too small
//! or misaligned, a misaligned float or size pointer, a snapshot length past the format's
//! maximum, overlapping buffers (an output with an input, another output, the storage or
//! the snapshot; the storage with the snapshot or key), storage without the magic (never
//! loaded, zeroed, unloaded, a failed load), storage whose check word does not match
//! (copied, moved, header overwritten), a state or action length that is not the loaded
//! shape. What it cannot detect is the caller's duty, stated in `lawer.h`: pointers to
//! buffers as long as their lengths say, snapshot bytes unchanged, storage not written nor
//! freed or reused while loaded (the magic and check word guard against accidents, not
//! forgery or stale storage), no load or unload racing another call on the same storage.
//! Evaluation only reads the storage and the snapshot, so one loaded policy may be evaluated
//! from several threads or interrupt handlers at once. Nothing allocates, nothing panics,
//! and no function has state outside the buffers it is given. Error codes are defined once,
//! in [`codes`].
#![cfg_attr(target_os = "none", no_std)]
#![deny(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

mod checks;
pub mod codes;
mod load;
mod policy;
pub mod selftest;
mod storage;

use checks::{aligned, disjoint, span};
use codes::*;
use core::mem::{align_of, size_of};
use storage::{loaded, storage_ok, Slot};

/// Bytes of storage a policy needs, whatever its shape.
#[no_mangle]
pub extern "C" fn lawer_storage_size() -> usize {
    size_of::<Slot>()
}

/// Alignment, in bytes, the storage needs.
#[no_mangle]
pub extern "C" fn lawer_storage_align() -> usize {
    align_of::<Slot>()
}

/// Loads and validates `len` snapshot bytes into `storage` (`storage_len` bytes); the shape
/// comes from the snapshot. Returns `LAWER_OK` or a negative code; on error the storage holds
/// no policy.
///
/// # Safety
/// `storage` must be NULL or point to `storage_len` writable bytes owned by the caller and
/// not in use by another call; `snapshot` must be NULL or point to `len` readable bytes
/// that stay valid and unchanged while the storage is used.
#[no_mangle]
pub unsafe extern "C" fn lawer_load(
    storage: *mut u8,
    storage_len: usize,
    snapshot: *const u8,
    len: usize,
) -> i32 {
    // SAFETY: the caller's guarantees are this function's.
    unsafe { load::load(storage, storage_len, snapshot, len, None) }
}

/// [`lawer_load`] for a snapshot that must be signed by `public_key` (32 bytes, Ed25519):
/// unsigned, signed by another key and changed after signing are `LAWER_E_UNSIGNED`,
/// `LAWER_E_OTHER_KEY` and `LAWER_E_SIGNATURE`.
///
/// # Safety
/// As [`lawer_load`]; `public_key` must be NULL or point to 32 readable bytes.
#[no_mangle]
pub unsafe extern "C" fn lawer_load_signed(
    storage: *mut u8,
    storage_len: usize,
    snapshot: *const u8,
    len: usize,
    public_key: *const u8,
) -> i32 {
    #[cfg(feature = "signature")]
    // SAFETY: the caller's guarantees are this function's.
    return unsafe { load::load(storage, storage_len, snapshot, len, Some(public_key)) };
    #[cfg(not(feature = "signature"))]
    {
        let _ = (storage, storage_len, snapshot, len, public_key);
        E_NO_VERIFIER
    }
}

/// Writes the loaded policy's state and action dims to `state_dim` and `action_dim`.
///
/// # Safety
/// `storage` as for [`lawer_evaluate`]; `state_dim` and `action_dim` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn lawer_shape(
    storage: *const u8,
    storage_len: usize,
    state_dim: *mut usize,
    action_dim: *mut usize,
) -> i32 {
    // SAFETY: the caller's guarantees.
    let result = unsafe { loaded(storage, storage_len) }.and_then(|l| {
        if state_dim.is_null() || action_dim.is_null() {
            return Err(E_NULL);
        }
        aligned(state_dim)?;
        aligned(action_dim)?;
        disjoint(&[span(state_dim, 1), span(action_dim, 1)], &l.inputs)?;
        Ok(l.shape)
    });
    match result {
        Ok((s, a)) => {
            // SAFETY: non-null, aligned, disjoint from each other, the storage and the
            // snapshot (checked); the caller guarantees they are writable.
            unsafe {
                state_dim.write(s);
                action_dim.write(a);
            }
            OK
        }
        Err(code) => code,
    }
}

/// Evaluates the policy in `storage` at `state` (`state_len` floats, the policy's state
/// dims): writes the mean action and its std (`action_len` floats each, the policy's action
/// dims) and the total kernel weight. `std` and `kernel_weight` may be NULL.
///
/// # Safety
/// `storage` must be NULL or point to `storage_len` readable bytes, given to a `lawer_load`
/// call and not written by the caller since; `state` must be NULL or point to `state_len`
/// readable floats; `mean` (and `std` unless NULL) NULL or `action_len` writable floats;
/// `kernel_weight` NULL or one writable float.
#[no_mangle]
pub unsafe extern "C" fn lawer_evaluate(
    storage: *const u8,
    storage_len: usize,
    state: *const f32,
    state_len: usize,
    mean: *mut f32,
    std: *mut f32,
    action_len: usize,
    kernel_weight: *mut f32,
) -> i32 {
    // SAFETY: the caller's guarantees.
    let l = match unsafe { loaded(storage, storage_len) } {
        Ok(l) => l,
        Err(code) => return code,
    };
    if state.is_null() || mean.is_null() {
        return E_NULL;
    }
    let checks = aligned(state)
        .and(aligned(mean))
        .and(aligned(std))
        .and(aligned(kernel_weight))
        .and(if l.shape == (state_len, action_len) {
            Ok(())
        } else {
            Err(E_SHAPE)
        });
    if let Err(code) = checks {
        return code;
    }
    // Every output against every other and against the state, the storage and the snapshot,
    // as integers, before any slice is made.
    let none = (0, 0);
    let outputs = [
        span(mean, action_len),
        if std.is_null() {
            none
        } else {
            span(std, action_len)
        },
        if kernel_weight.is_null() {
            none
        } else {
            span(kernel_weight, 1)
        },
    ];
    let [slot, snapshot] = l.inputs;
    if let Err(code) = disjoint(&outputs, &[span(state, state_len), slot, snapshot]) {
        return code;
    }
    // SAFETY: non-null, aligned, the lengths the shape's (checked), no output sharing a byte
    // with another buffer (checked); the caller guarantees the lengths readable/writable and
    // the storage as `lawer_load` left it.
    let (policy, state, mean, std) = unsafe {
        (
            l.policy(),
            core::slice::from_raw_parts(state, state_len),
            core::slice::from_raw_parts_mut(mean, action_len),
            (!std.is_null()).then(|| core::slice::from_raw_parts_mut(std, action_len)),
        )
    };
    match policy.get().evaluate(state, mean, std) {
        Ok(w) => {
            if !kernel_weight.is_null() {
                // SAFETY: non-null, aligned, disjoint (checked), writable by the caller's
                // guarantee.
                unsafe { kernel_weight.write(w) };
            }
            OK
        }
        Err(code) => code,
    }
}

/// Marks `storage` as holding no policy (a later evaluate gives `LAWER_E_NOT_LOADED`).
///
/// # Safety
/// `storage` must be NULL or point to `storage_len` writable bytes not in use by another
/// call.
#[no_mangle]
pub unsafe extern "C" fn lawer_unload(storage: *mut u8, storage_len: usize) -> i32 {
    if let Err(code) = storage_ok(storage, storage_len) {
        return code;
    }
    let slot = storage as *mut Slot;
    // SAFETY: checked non-null, large and aligned.
    unsafe {
        core::ptr::addr_of_mut!((*slot).magic).write(0);
        core::ptr::addr_of_mut!((*slot).check).write(0);
    }
    OK
}

/// The library's version, NUL-terminated (`LAWER_VERSION` in `lawer.h` is the header's).
#[no_mangle]
pub extern "C" fn lawer_version() -> *const u8 {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr()
}

/// Writes what identifies the loaded policy to `info`: content digest, snapshot format, support
/// points, cut-off, dims and kind.
///
/// # Safety
/// `storage` as for [`lawer_evaluate`]; `info` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn lawer_info(
    storage: *const u8,
    storage_len: usize,
    info: *mut selftest::lawer_info_t,
) -> i32 {
    // SAFETY: the caller's guarantees.
    let l = match unsafe { loaded(storage, storage_len) } {
        Ok(l) => l,
        Err(code) => return code,
    };
    if info.is_null() {
        return E_NULL;
    }
    if let Err(code) = aligned(info).and(disjoint(&[span(info, 1)], &l.inputs)) {
        return code;
    }
    // SAFETY: the storage as `lawer_load` left it (checked header, caller's guarantee).
    let p = unsafe { l.policy() }.get();
    let (m, cutoff) = p.size();
    let (s, a) = p.shape();
    let value = selftest::lawer_info_t {
        content_digest: p.content_digest(),
        format: u32::from(lawer_shared::snapshot::VERSION),
        support_points: m as u32,
        cutoff,
        state_dim: s as u8,
        action_dim: a as u8,
        fixed_point: u8::from(p.fixed_point()),
        reserved: 0,
    };
    // SAFETY: non-null, aligned, disjoint from the storage and the snapshot (checked);
    // writable by the caller's guarantee.
    unsafe { info.write(value) };
    OK
}

/// Runs the golden self-test of the loaded policy against `golden` (the arrays of a `lawer
/// golden` header): `LAWER_OK`, `LAWER_E_SELFTEST_IDENTITY` (another snapshot), or
/// `LAWER_E_SELFTEST_MISMATCH` with the first state out of tolerance in `failed_index`
/// (which may be NULL).
///
/// # Safety
/// `storage` as for [`lawer_evaluate`]; `golden` NULL or a readable `lawer_golden_t` whose
/// arrays are NULL or as long as its counts say; `failed_index` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn lawer_selftest(
    storage: *const u8,
    storage_len: usize,
    golden: *const selftest::lawer_golden_t,
    failed_index: *mut usize,
) -> i32 {
    // SAFETY: the caller's guarantees.
    let l = match unsafe { loaded(storage, storage_len) } {
        Ok(l) => l,
        Err(code) => return code,
    };
    if golden.is_null() {
        return E_NULL;
    }
    if let Err(code) = aligned(golden).and(aligned(failed_index)) {
        return code;
    }
    if !failed_index.is_null() {
        if let Err(code) = disjoint(&[span(failed_index, 1)], &l.inputs) {
            return code;
        }
    }
    // SAFETY: non-null and aligned (checked); readable by the caller's guarantee.
    let g = unsafe { &*golden };
    // SAFETY: the storage as `lawer_load` left it.
    let p = unsafe { l.policy() }.get();
    // SAFETY: each array checked non-null and aligned with its length from the counts; the
    // caller guarantees them readable for those lengths.
    let flat = match unsafe { selftest::arrays(g, p.shape()) } {
        Ok(f) => f,
        Err(code) => return code,
    };
    match p.selftest(&flat) {
        Ok(()) => OK,
        Err((code, index)) => {
            if !failed_index.is_null() {
                // SAFETY: non-null, aligned, disjoint (checked), writable by the caller.
                unsafe { failed_index.write(index) };
            }
            code
        }
    }
}

/// A NUL-terminated description of an error code; never NULL.
#[no_mangle]
pub extern "C" fn lawer_error_message(code: i32) -> *const u8 {
    codes::message(code).as_ptr()
}

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
