//! The caller's storage: what a load writes there ([`Slot`]: header words, then the policy),
//! the checks of a storage pointer and length, and the checks of storage that should hold a
//! loaded policy, made on its header words before the policy is referenced.

use crate::checks::span;
use crate::codes::{E_MISALIGNED, E_NOT_LOADED, E_NULL, E_STORAGE_SIZE, E_WRONG_STORAGE};
use crate::policy::AnyPolicy;
use core::mem::{align_of, size_of};

/// Written first in loaded storage ("LAWP").
pub(crate) const MAGIC: u32 = 0x4C41_5750;

/// What loaded storage holds. The header words are plain integers, read and checked before
/// the policy is referenced.
#[repr(C)]
pub(crate) struct Slot {
    pub(crate) magic: u32,
    /// State dims | action dims << 8.
    pub(crate) shape: u32,
    /// Address and length of the snapshot bytes the policy reads (for the overlap checks).
    pub(crate) snapshot: usize,
    pub(crate) snapshot_len: usize,
    /// [`check`] of the storage's address and the words above: storage copied elsewhere, or
    /// bytes that merely start with the magic, fail it.
    pub(crate) check: usize,
    pub(crate) policy: AnyPolicy,
}

/// The check word of a slot at `address` with the given header words: an accident detector
/// (a mixing function anyone can compute), not a proof that the storage was loaded.
pub(crate) fn check(address: usize, shape: u32, snapshot: usize, snapshot_len: usize) -> usize {
    let mix = |h: usize, v: usize| (h ^ v).wrapping_mul(0x9E37_79B9).rotate_left(13);
    [shape as usize, snapshot, snapshot_len]
        .into_iter()
        .fold(mix(0x5A5A_A5A5, address), mix)
}

/// The storage pointer if it is non-null, large and aligned enough.
pub(crate) fn storage_ok(storage: *const u8, storage_len: usize) -> Result<usize, i32> {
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

/// Storage that passed every check that can be made of loaded storage.
pub(crate) struct Loaded {
    slot: *const Slot,
    /// `(state dims, action dims)`, from the checked header.
    pub(crate) shape: (usize, usize),
    /// The address ranges no output may touch: the slot and the snapshot bytes.
    pub(crate) inputs: [(usize, usize); 2],
}

impl Loaded {
    /// The policy.
    ///
    /// # Safety
    /// No output of the call overlaps `inputs` (checked by the caller of this), and the
    /// storage holds what `lawer_load` wrote there (lawer.h: the caller's duty).
    pub(crate) unsafe fn policy<'a>(&self) -> &'a AnyPolicy {
        // SAFETY: as above.
        unsafe { &(*self.slot).policy }
    }
}

/// The checks of loaded storage, on its header words only: the policy is not referenced.
///
/// # Safety
/// `storage` must be NULL or point to `storage_len` readable bytes.
pub(crate) unsafe fn loaded(storage: *const u8, storage_len: usize) -> Result<Loaded, i32> {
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
