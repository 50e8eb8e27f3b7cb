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
    /// State dims | action dims << 8.
    shape: u32,
    /// Address and length of the snapshot bytes the policy reads (for the overlap checks).
    snapshot: usize,
    snapshot_len: usize,
    /// [`check`] of the storage's address and the words above: storage copied elsewhere, or
    /// bytes that merely start with the magic, fail it.
    check: usize,
    policy: AnyPolicy,
}

/// The check word of a slot at `address` with the given header words: an accident detector
/// (a mixing function anyone can compute), not a proof that the storage was loaded.
fn check(address: usize, shape: u32, snapshot: usize, snapshot_len: usize) -> usize {
    let mix = |h: usize, v: usize| (h ^ v).wrapping_mul(0x9E37_79B9).rotate_left(13);
    [shape as usize, snapshot, snapshot_len]
        .into_iter()
        .fold(mix(0x5A5A_A5A5, address), mix)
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

/// The addresses `[start, end)` of `n` values of `T` at `p`, compared as integers (nothing
/// is read); `end` saturates, so a range that would wrap counts as reaching the top.
fn span<T>(p: *const T, n: usize) -> (usize, usize) {
    let start = p.addr();
    (
        start,
        start.saturating_add(n.saturating_mul(size_of::<T>())),
    )
}

/// Whether two non-empty address ranges share a byte.
fn overlap(a: (usize, usize), b: (usize, usize)) -> bool {
    a.0 < a.1 && b.0 < b.1 && a.0 < b.1 && b.0 < a.1
}

/// `Err(E_OVERLAP)` if an output range shares a byte with another output or an input.
fn disjoint(outputs: &[(usize, usize)], inputs: &[(usize, usize)]) -> Result<(), i32> {
    for (i, &o) in outputs.iter().enumerate() {
        let others = outputs[i + 1..].iter().chain(inputs);
        if others.into_iter().any(|&x| overlap(o, x)) {
            return Err(E_OVERLAP);
        }
    }
    Ok(())
}

/// `Err(E_MISALIGNED)` unless `p` (NULL allowed) is aligned for `T`.
fn aligned<T>(p: *const T) -> Result<(), i32> {
    if p.addr().is_multiple_of(align_of::<T>()) {
        Ok(())
    } else {
        Err(E_MISALIGNED)
    }
}

/// The storage pointer if it is non-null, large and aligned enough.
fn storage_ok(storage: *const u8, storage_len: usize) -> Result<usize, i32> {
    if storage.is_null() {
        return Err(E_NULL);
    }
    if storage_len < size_of::<Slot>() {
        return Err(E_STORAGE_SIZE);
    }
    if !storage.addr().is_multiple_of(align_of::<Slot>()) {
        return Err(E_MISALIGNED);
    }
    Ok(storage.addr())
}

/// # Safety
/// As [`lawer_load_signed`]; `public_key` is the key or, for an unsigned load, `None`.
unsafe fn load(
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
/// As [`lawer_load_signed`], and `slot` (at `address`) is the checked storage.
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
    let (s, a) = policy.shape();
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
    // SAFETY: the caller's guarantees are this function's.
    unsafe { load(storage, storage_len, snapshot, len, Some(public_key)) }
}

/// Storage that passed every check that can be made of loaded storage.
struct Loaded {
    slot: *const Slot,
    /// `(state dims, action dims)`, from the checked header.
    shape: (usize, usize),
    /// The address ranges no output may touch: the slot and the snapshot bytes.
    inputs: [(usize, usize); 2],
}

impl Loaded {
    /// The policy.
    ///
    /// # Safety
    /// No output of the call overlaps `inputs` (checked by the caller of this), and the
    /// storage holds what `lawer_load` wrote there (lawer.h: the caller's duty).
    unsafe fn policy<'a>(&self) -> &'a AnyPolicy {
        // SAFETY: as above.
        unsafe { &(*self.slot).policy }
    }
}

/// The checks of loaded storage, on its header words only: the policy is not referenced.
///
/// # Safety
/// `storage` must be NULL or point to `storage_len` readable bytes.
unsafe fn loaded(storage: *const u8, storage_len: usize) -> Result<Loaded, i32> {
    let address = storage_ok(storage, storage_len)?;
    let slot = storage as *const Slot;
    // SAFETY: the storage is non-null, aligned and a Slot long; the header words are plain
    // integers, valid for any bits.
    let (magic, shape, snapshot, snapshot_len, stored) = unsafe {
        (
            core::ptr::addr_of!((*slot).magic).read(),
            core::ptr::addr_of!((*slot).shape).read(),
            core::ptr::addr_of!((*slot).snapshot).read(),
            core::ptr::addr_of!((*slot).snapshot_len).read(),
            core::ptr::addr_of!((*slot).check).read(),
        )
    };
    if magic != MAGIC {
        return Err(E_NOT_LOADED);
    }
    if stored != check(address, shape, snapshot, snapshot_len) {
        return Err(E_WRONG_STORAGE);
    }
    Ok(Loaded {
        slot,
        shape: ((shape & 0xFF) as usize, (shape >> 8) as usize),
        inputs: [
            span(slot, 1),
            (snapshot, snapshot.saturating_add(snapshot_len)),
        ],
    })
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
    match policy.evaluate(state, mean, std) {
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
