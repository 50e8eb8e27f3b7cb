//! `lawer-ffi`: the runtime for firmware written in C (`include/lawer.h`).
//!
//! The caller owns the storage: it asks for its size and alignment, hands a buffer to
//! `lawer_<dims>_load`, then evaluates with `lawer_<dims>_evaluate`. Functions exist per
//! state x action dims of the built-in tasks (`p2x1` pendulum, `p4x1` acrobot, `p4x2`
//! puddle-2d, `p6x3` puddle-3d). The policy reads the snapshot bytes in place (any number of
//! support points, no copy), so they must stay valid while the storage is used. Every
//! function checks its pointers, sizes and alignment and returns a negative code instead of
//! misbehaving; nothing allocates and nothing panics.
#![cfg_attr(target_os = "none", no_std)]
#![deny(missing_docs)]

use core::mem::{align_of, size_of};
use lawer_runtime::{Policy, SnapshotError};

/// Tag written in front of a loaded policy, so `evaluate` refuses storage never loaded.
const TAG: u32 = 0x4C41_5752; // "LAWR"

/// Success.
pub const LAWER_OK: i32 = 0;
/// A null pointer, too small or misaligned storage.
pub const LAWER_E_ARGUMENT: i32 = -1;
/// `evaluate` on storage that holds no loaded policy.
pub const LAWER_E_NOT_LOADED: i32 = -2;
/// A NaN or infinite state component.
pub const LAWER_E_STATE: i32 = -3;

/// The error code of a snapshot error (`-10` and below, see `lawer.h`).
fn code(e: SnapshotError) -> i32 {
    match e {
        SnapshotError::Truncated { .. } => -10,
        SnapshotError::BadMagic => -11,
        SnapshotError::UnknownVersion(_) => -12,
        SnapshotError::TrailingBytes { .. } => -13,
        SnapshotError::BadCrc { .. } => -14,
        SnapshotError::Decode => -15,
        SnapshotError::UnknownTask(_) => -16,
        SnapshotError::BadDimension { .. } => -17,
        SnapshotError::BadArrayLength { .. } => -18,
        SnapshotError::NonFinite { .. } => -19,
        SnapshotError::NonPositive { .. } => -20,
        SnapshotError::InvalidBounds => -21,
        SnapshotError::DimensionMismatch { .. } => -22,
        SnapshotError::UnsupportedFlags(_) => -24,
        SnapshotError::TooLarge { .. } => -25,
        SnapshotError::BadGrid { .. } => -26,
        SnapshotError::CellTableBounds => -27,
        SnapshotError::CellTableUnordered { .. } => -28,
        SnapshotError::PointInWrongCell { .. } => -30,
        SnapshotError::IdentityTooLong => -31,
        SnapshotError::Unsigned => -32,
        SnapshotError::SignedByOtherKey => -33,
        SnapshotError::BadSignature => -34,
        _ => -29,
    }
}

/// A short description of an error code, NUL-terminated; never null.
#[no_mangle]
pub extern "C" fn lawer_error_message(code: i32) -> *const u8 {
    let s: &'static [u8] = match code {
        0 => b"ok\0",
        -1 => b"null pointer, or storage too small or misaligned\0",
        -2 => b"storage holds no loaded policy\0",
        -3 => b"state has a NaN or infinite component\0",
        -10 => b"truncated snapshot\0",
        -11 => b"bad magic (not a lawer snapshot)\0",
        -12 => b"unknown snapshot format version\0",
        -13 => b"trailing bytes after the snapshot\0",
        -14 => b"checksum mismatch (corrupt snapshot)\0",
        -15 => b"payload could not be decoded\0",
        -16 => b"unknown task\0",
        -17 => b"dimension out of range\0",
        -18 => b"array length disagrees with the dims\0",
        -19 => b"NaN or infinite number in the snapshot\0",
        -20 => b"non-positive bandwidth, ridge, sigma_init or alpha0\0",
        -21 => b"action bounds not ordered\0",
        -22 => b"snapshot dims differ from the storage's\0",
        -24 => b"unsupported snapshot header flags\0",
        -25 => b"snapshot larger than the format's maximum\0",
        -26 => b"malformed index grid\0",
        -27 => b"index cell table does not span the points\0",
        -28 => b"index cell table out of order\0",
        -30 => b"support point outside its index cell\0",
        -31 => b"snapshot identity too long\0",
        -32 => b"snapshot is not signed\0",
        -33 => b"snapshot signed by another key\0",
        -34 => b"snapshot signature does not verify\0",
        _ => b"unknown error\0",
    };
    s.as_ptr()
}

macro_rules! c_api {
    ($slot:ident, $s:literal, $a:literal, $size:ident, $align:ident, $load:ident, $eval:ident) => {
        #[repr(C)]
        struct $slot {
            tag: u32,
            // The snapshot bytes stay the caller's: the policy reads them in place, so they
            // must outlive every use of the storage (see lawer.h).
            policy: Policy<'static, $s, $a>,
        }

        /// Bytes of storage the policy of these dims needs.
        #[no_mangle]
        pub extern "C" fn $size() -> usize {
            size_of::<$slot>()
        }

        /// Alignment the storage needs.
        #[no_mangle]
        pub extern "C" fn $align() -> usize {
            align_of::<$slot>()
        }

        /// Loads and validates `len` snapshot bytes into `storage` (`storage_len` bytes).
        /// Returns `LAWER_OK` or a negative code; on error the storage holds no policy.
        ///
        /// # Safety
        /// `storage` must point to `storage_len` writable bytes and `snapshot` to `len`
        /// readable bytes, or be null (which is reported).
        #[no_mangle]
        pub unsafe extern "C" fn $load(
            storage: *mut u8,
            storage_len: usize,
            snapshot: *const u8,
            len: usize,
        ) -> i32 {
            if storage.is_null()
                || snapshot.is_null()
                || storage_len < size_of::<$slot>()
                || (storage as usize) % align_of::<$slot>() != 0
            {
                return LAWER_E_ARGUMENT;
            }
            let slot = storage as *mut $slot;
            // SAFETY: the caller guarantees `len` readable bytes at `snapshot` that stay valid
            // and unchanged while the storage is used (lawer.h).
            let bytes: &'static [u8] = unsafe { core::slice::from_raw_parts(snapshot, len) };
            // SAFETY: the storage is checked non-null, large and aligned enough; the tag is
            // written first so that a failed load leaves it unloaded.
            unsafe { core::ptr::addr_of_mut!((*slot).tag).write(0) };
            match Policy::<$s, $a>::load(bytes) {
                Ok(policy) => {
                    // SAFETY: as above.
                    unsafe { slot.write($slot { tag: TAG, policy }) };
                    LAWER_OK
                }
                Err(e) => code(e),
            }
        }

        /// Evaluates the policy in `storage` at `state` (`S` floats): writes the mean
        /// action and its std (`A` floats each) and the total kernel weight. `std` and
        /// `kernel_weight` may be null.
        ///
        /// # Safety
        /// `storage` must be what a `load` call was given; `state`, `mean` (and `std` unless
        /// null) must point to `S` / `A` floats, `kernel_weight` to one float unless null.
        #[no_mangle]
        pub unsafe extern "C" fn $eval(
            storage: *const u8,
            state: *const f32,
            mean: *mut f32,
            std: *mut f32,
            kernel_weight: *mut f32,
        ) -> i32 {
            if storage.is_null()
                || state.is_null()
                || mean.is_null()
                || (storage as usize) % align_of::<$slot>() != 0
            {
                return LAWER_E_ARGUMENT;
            }
            // SAFETY: the caller passes the storage it loaded; the tag guards the rest.
            let slot = unsafe { &*(storage as *const $slot) };
            if slot.tag != TAG {
                return LAWER_E_NOT_LOADED;
            }
            let mut s = [0.0f32; $s];
            // SAFETY: the caller guarantees S readable floats.
            s.copy_from_slice(unsafe { core::slice::from_raw_parts(state, $s) });
            match slot.policy.evaluate(&s) {
                Ok(out) => {
                    // SAFETY: the caller guarantees A writable floats (one for the weight).
                    unsafe {
                        core::slice::from_raw_parts_mut(mean, $a).copy_from_slice(&out.mean);
                        if !std.is_null() {
                            core::slice::from_raw_parts_mut(std, $a).copy_from_slice(&out.std);
                        }
                        if !kernel_weight.is_null() {
                            kernel_weight.write(out.kernel_weight);
                        }
                    }
                    LAWER_OK
                }
                Err(_) => LAWER_E_STATE,
            }
        }
    };
}

c_api!(
    SlotP2x1,
    2,
    1,
    lawer_p2x1_storage_size,
    lawer_p2x1_storage_align,
    lawer_p2x1_load,
    lawer_p2x1_evaluate
);
c_api!(
    SlotP4x1,
    4,
    1,
    lawer_p4x1_storage_size,
    lawer_p4x1_storage_align,
    lawer_p4x1_load,
    lawer_p4x1_evaluate
);
c_api!(
    SlotP4x2,
    4,
    2,
    lawer_p4x2_storage_size,
    lawer_p4x2_storage_align,
    lawer_p4x2_load,
    lawer_p4x2_evaluate
);
c_api!(
    SlotP6x3,
    6,
    3,
    lawer_p6x3_storage_size,
    lawer_p6x3_storage_align,
    lawer_p6x3_load,
    lawer_p6x3_evaluate
);

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
