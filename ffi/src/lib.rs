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
//! used. Every misuse the library can detect is an error code, never undefined behaviour: a
//! NULL pointer, storage too small or misaligned, storage never loaded (or unloaded),
//! storage loaded at another address (copied), a state or action length that is not the
//! loaded shape. Nothing allocates and nothing panics. Error codes are defined once, in
//! [`codes`].
#![cfg_attr(target_os = "none", no_std)]
#![deny(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod codes;

use codes::*;
use core::mem::{align_of, size_of};
use lawer_runtime::{Policy, QuantizedPolicy};
use lawer_shared::snapshot::{self, PUBLIC_KEY_LEN};

/// Written first in loaded storage ("LAWP").
const MAGIC: u32 = 0x4C41_5750;

macro_rules! shapes {
    ($($variant:ident = ($s:literal, $a:literal)),* $(,)?) => {
        /// A loaded policy of any supported shape, f32 or fixed point.
        enum AnyPolicy {
            $($variant(Kind<Policy<'static, $s, $a>, QuantizedPolicy<'static, $s, $a>>),)*
        }

        impl AnyPolicy {
            /// Decodes a checked (and, if asked, verified) `frame` as a policy of `s` x `a` dims.
            fn load(frame: snapshot::Frame<'static>, s: usize, a: usize) -> Result<Self, i32> {
                match (s, a, frame.quantized) {
                    $(($s, $a, false) => Policy::<$s, $a>::from_frame(frame)
                        .map(|p| AnyPolicy::$variant(Kind::F32(p)))
                        .map_err(snapshot_code),
                    ($s, $a, true) => QuantizedPolicy::<$s, $a>::from_frame(frame)
                        .map(|p| AnyPolicy::$variant(Kind::Fixed(p)))
                        .map_err(snapshot_code),)*
                    // A shape without code here: the snapshot's own errors come first.
                    (_, _, quantized) => {
                        if quantized {
                            lawer_shared::quant::decode(frame.payload).map_err(snapshot_code)?;
                        } else {
                            snapshot::decode_frame(&frame).map_err(snapshot_code)?;
                        }
                        Err(E_UNSUPPORTED_SHAPE)
                    }
                }
            }

            /// `(state dims, action dims)`.
            fn shape(&self) -> (usize, usize) {
                match self {
                    $(AnyPolicy::$variant(_) => ($s, $a),)*
                }
            }

            /// Evaluates at `state`, writes mean and std; returns the kernel weight.
            fn evaluate(&self, state: &[f32], mean: &mut [f32], std: Option<&mut [f32]>) -> Result<f32, i32> {
                match self {
                    $(AnyPolicy::$variant(p) => {
                        let s: [f32; $s] = state.try_into().map_err(|_| E_SHAPE)?;
                        let out = match p {
                            Kind::F32(p) => p.evaluate(&s),
                            Kind::Fixed(p) => p.evaluate(&s),
                        }
                        .map_err(|_| E_STATE)?;
                        mean.iter_mut().zip(out.mean).for_each(|(m, v)| *m = v);
                        if let Some(std) = std {
                            std.iter_mut().zip(out.std).for_each(|(m, v)| *m = v);
                        }
                        Ok(out.kernel_weight)
                    })*
                }
            }
        }
    };
}

/// The two kinds of policy of one shape.
enum Kind<F, Q> {
    F32(F),
    Fixed(Q),
}

shapes!(
    S1A1 = (1, 1),
    S1A2 = (1, 2),
    S1A3 = (1, 3),
    S2A1 = (2, 1),
    S2A2 = (2, 2),
    S2A3 = (2, 3),
    S3A1 = (3, 1),
    S3A2 = (3, 2),
    S3A3 = (3, 3),
    S4A1 = (4, 1),
    S4A2 = (4, 2),
    S4A3 = (4, 3),
    S5A1 = (5, 1),
    S5A2 = (5, 2),
    S5A3 = (5, 3),
    S6A1 = (6, 1),
    S6A2 = (6, 2),
    S6A3 = (6, 3),
);

/// What loaded storage holds. The header words are plain integers, read and checked before
/// the policy is referenced.
#[repr(C)]
struct Slot {
    magic: u32,
    shape: u32,
    /// [`check`] of the storage's address and shape: storage copied elsewhere, or bytes that
    /// merely start with the magic, fail it.
    check: usize,
    policy: AnyPolicy,
}

fn check(address: usize, shape: u32) -> usize {
    (address ^ 0x5A5A_A5A5).wrapping_mul(0x9E37_79B9) ^ shape as usize
}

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

/// The storage pointer if it is non-null, large and aligned enough.
fn storage_ok(storage: *const u8, storage_len: usize) -> Result<usize, i32> {
    if storage.is_null() {
        return Err(E_NULL);
    }
    if storage_len < size_of::<Slot>() {
        return Err(E_STORAGE_SIZE);
    }
    if !(storage as usize).is_multiple_of(align_of::<Slot>()) {
        return Err(E_MISALIGNED);
    }
    Ok(storage as usize)
}

/// # Safety
/// As [`lawer_load_signed`]; `trusted` is the key or `None`.
unsafe fn load(
    storage: *mut u8,
    storage_len: usize,
    snapshot: *const u8,
    len: usize,
    trusted: Option<&[u8; PUBLIC_KEY_LEN]>,
) -> i32 {
    let address = match storage_ok(storage, storage_len) {
        Ok(a) => a,
        Err(code) => return code,
    };
    let slot = storage as *mut Slot;
    // SAFETY: the storage is non-null, aligned and at least a Slot long (checked); the magic
    // is cleared first, so a failed load leaves the storage unloaded.
    unsafe { core::ptr::addr_of_mut!((*slot).magic).write(0) };
    if snapshot.is_null() {
        return E_NULL;
    }
    // SAFETY: the caller guarantees `len` readable bytes at `snapshot` that stay valid and
    // unchanged while the storage is used (lawer.h).
    let bytes: &'static [u8] = unsafe { core::slice::from_raw_parts(snapshot, len) };
    // The payload's first bytes are the task, state and action dims (postcard writes a u8 as
    // one byte); the load below validates everything, those included.
    // Framed (CRC) once, verified once, decoded once.
    let frame = match snapshot::frame(bytes) {
        Ok(f) => f,
        Err(e) => return snapshot_code(e),
    };
    if let Some(key) = trusted {
        if let Err(e) = lawer_runtime::signature::verify(&frame, key) {
            return snapshot_code(e);
        }
    }
    let dims = match frame.payload {
        [_, s, a, ..] => (*s as usize, *a as usize),
        _ => return E_DECODE,
    };
    match AnyPolicy::load(frame, dims.0, dims.1) {
        Ok(policy) => {
            let shape = (dims.0 as u32) | (dims.1 as u32) << 8;
            let value = Slot {
                magic: MAGIC,
                shape,
                check: check(address, shape),
                policy,
            };
            // SAFETY: as above; the storage is the caller's and not otherwise in use.
            unsafe { slot.write(value) };
            OK
        }
        Err(code) => code,
    }
}

/// Loads and validates `len` snapshot bytes into `storage` (`storage_len` bytes); the shape
/// comes from the snapshot. Returns `LAWER_OK` or a negative code; on error the storage holds
/// no policy.
///
/// # Safety
/// `storage` must be NULL or point to `storage_len` writable bytes owned by the caller;
/// `snapshot` must be NULL or point to `len` readable bytes that stay valid and unchanged
/// while the storage is used.
#[no_mangle]
pub unsafe extern "C" fn lawer_load(
    storage: *mut u8,
    storage_len: usize,
    snapshot: *const u8,
    len: usize,
) -> i32 {
    // SAFETY: the caller's guarantees are this function's.
    unsafe { load(storage, storage_len, snapshot, len, None) }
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
    if public_key.is_null() {
        if !storage.is_null() && storage_ok(storage, storage_len).is_ok() {
            // SAFETY: checked as in `load`: the storage is left unloaded.
            unsafe { core::ptr::addr_of_mut!((*(storage as *mut Slot)).magic).write(0) };
        }
        return E_NULL;
    }
    // SAFETY: the caller guarantees 32 readable bytes at `public_key`.
    let key = unsafe { &*(public_key as *const [u8; PUBLIC_KEY_LEN]) };
    // SAFETY: the caller's guarantees are this function's.
    unsafe { load(storage, storage_len, snapshot, len, Some(key)) }
}

/// The loaded policy in `storage`, after every check that can be made.
///
/// # Safety
/// `storage` must be NULL or point to `storage_len` readable bytes.
unsafe fn loaded<'a>(storage: *const u8, storage_len: usize) -> Result<&'a AnyPolicy, i32> {
    let address = storage_ok(storage, storage_len)?;
    let slot = storage as *const Slot;
    // SAFETY: the storage is non-null, aligned and a Slot long; the header words are plain
    // integers, valid for any bits.
    let (magic, shape, stored) = unsafe {
        (
            core::ptr::addr_of!((*slot).magic).read(),
            core::ptr::addr_of!((*slot).shape).read(),
            core::ptr::addr_of!((*slot).check).read(),
        )
    };
    if magic != MAGIC {
        return Err(E_NOT_LOADED);
    }
    if stored != check(address, shape) {
        return Err(E_WRONG_STORAGE);
    }
    // SAFETY: magic and check say `lawer_load` wrote a Slot at this address, and the caller
    // has not written the storage since (lawer.h).
    Ok(unsafe { &(*slot).policy })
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
    let policy = match unsafe { loaded(storage, storage_len) } {
        Ok(p) => p,
        Err(code) => return code,
    };
    if state_dim.is_null() || action_dim.is_null() {
        return E_NULL;
    }
    let (s, a) = policy.shape();
    // SAFETY: non-null, and the caller guarantees they are writable.
    unsafe {
        state_dim.write(s);
        action_dim.write(a);
    }
    OK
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
    let policy = match unsafe { loaded(storage, storage_len) } {
        Ok(p) => p,
        Err(code) => return code,
    };
    if state.is_null() || mean.is_null() {
        return E_NULL;
    }
    if policy.shape() != (state_len, action_len) {
        return E_SHAPE;
    }
    // SAFETY: non-null; the caller guarantees the lengths, now known to be the shape's.
    let (state, mean, std) = unsafe {
        (
            core::slice::from_raw_parts(state, state_len),
            core::slice::from_raw_parts_mut(mean, action_len),
            (!std.is_null()).then(|| core::slice::from_raw_parts_mut(std, action_len)),
        )
    };
    match policy.evaluate(state, mean, std) {
        Ok(w) => {
            if !kernel_weight.is_null() {
                // SAFETY: non-null and writable by the caller's guarantee.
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
/// `storage` must be NULL or point to `storage_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn lawer_unload(storage: *mut u8, storage_len: usize) -> i32 {
    if let Err(code) = storage_ok(storage, storage_len) {
        return code;
    }
    // SAFETY: checked non-null, large and aligned.
    unsafe { core::ptr::addr_of_mut!((*(storage as *mut Slot)).magic).write(0) };
    OK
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
