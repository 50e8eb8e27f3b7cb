//! The misuse `lawer.h` says is detected, called through the `extern "C"` functions
//! directly: overlapping buffers, lengths past the format's maximum (refused before any byte
//! is read), never-loaded and zeroed storage, NULL and misaligned pointers; and concurrent
//! evaluation of one loaded policy, which the header promises is safe.

use lawer_ffi::codes::*;
use lawer_ffi::{
    lawer_evaluate, lawer_load, lawer_load_signed, lawer_shape, lawer_storage_align,
    lawer_storage_size, lawer_unload,
};
use lawer_shared::snapshot::MAX_SNAPSHOT_LEN;
use std::ptr::{null, null_mut};

/// Storage with room and alignment to spare.
#[repr(C, align(16))]
struct Storage([u8; 2048]);

impl Storage {
    fn new() -> Box<Self> {
        assert!(lawer_storage_size() <= 2048 && 16 % lawer_storage_align() == 0);
        Box::new(Storage([0; 2048]))
    }
    fn ptr(&mut self) -> *mut u8 {
        self.0.as_mut_ptr()
    }
}

fn fixture() -> Vec<u8> {
    std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/pendulum.lawer"
    ))
    .unwrap()
}

fn test_key() -> [u8; 32] {
    let hex = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/signed/test-key.pub"
    ))
    .unwrap();
    let mut key = [0; 32];
    for (i, k) in key.iter_mut().enumerate() {
        *k = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap();
    }
    key
}

/// Storage holding the pendulum fixture (2 state dims, 1 action dim).
fn loaded(snapshot: &[u8]) -> Box<Storage> {
    let mut st = Storage::new();
    let rc = unsafe {
        lawer_load(
            st.ptr(),
            lawer_storage_size(),
            snapshot.as_ptr(),
            snapshot.len(),
        )
    };
    assert_eq!(rc, OK);
    st
}

/// `lawer_evaluate` on `st` with the fixture's lengths (2 and 1).
unsafe fn evaluate(
    st: &Storage,
    state: *const f32,
    mean: *mut f32,
    std: *mut f32,
    w: *mut f32,
) -> i32 {
    unsafe {
        lawer_evaluate(
            st.0.as_ptr(),
            lawer_storage_size(),
            state,
            2,
            mean,
            std,
            1,
            w,
        )
    }
}

#[test]
fn overlapping_state_and_mean_are_refused_and_nothing_is_written() {
    let snap = fixture();
    let st = loaded(&snap);
    // mean is state[0]: the same address.
    let mut buf = [0.5f32, -1.0, 7.0, 7.0];
    let p = buf.as_mut_ptr();
    assert_eq!(
        unsafe { evaluate(&st, p, p, null_mut(), null_mut()) },
        E_OVERLAP
    );
    // mean is state[1]: the last float of the state.
    assert_eq!(
        unsafe { evaluate(&st, p, p.add(1), null_mut(), null_mut()) },
        E_OVERLAP
    );
    // std, kernel_weight inside the state.
    let mut mean = 0.0f32;
    assert_eq!(
        unsafe { evaluate(&st, p, &mut mean, p.add(1), null_mut()) },
        E_OVERLAP
    );
    assert_eq!(
        unsafe { evaluate(&st, p, &mut mean, null_mut(), p) },
        E_OVERLAP
    );
    assert_eq!(buf, [0.5, -1.0, 7.0, 7.0], "a refused call writes nothing");
    assert_eq!(mean, 0.0);
    // Right after the state: no overlap, and the state is read as it was.
    let state = [0.5f32, -1.0];
    let (mut m, mut s, mut w) = (0.0f32, 0.0f32, 0.0f32);
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), &mut m, &mut s, &mut w) },
        OK
    );
    assert_eq!(
        unsafe { evaluate(&st, p, p.add(2), p.add(3), null_mut()) },
        OK
    );
    assert_eq!(buf, [0.5, -1.0, m, s]);
}

#[test]
fn overlapping_outputs_are_refused() {
    let snap = fixture();
    let st = loaded(&snap);
    let state = [0.5f32, -1.0];
    let mut out = [9.0f32; 2];
    let o = out.as_mut_ptr();
    // mean and std the same float; kernel_weight on mean or std.
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), o, o, null_mut()) },
        E_OVERLAP
    );
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), o, null_mut(), o) },
        E_OVERLAP
    );
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), o, o.add(1), o.add(1)) },
        E_OVERLAP
    );
    assert_eq!(out, [9.0; 2]);
    // An output inside the storage (it would overwrite the policy) or the snapshot bytes.
    let inside = unsafe { st.0.as_ptr().add(lawer_storage_size() - 4) } as *mut f32;
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), inside, null_mut(), null_mut()) },
        E_OVERLAP
    );
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), o, inside, null_mut()) },
        E_OVERLAP
    );
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), o, null_mut(), inside) },
        E_OVERLAP
    );
    let mut snap = snap;
    let at = snap.as_ptr().align_offset(4) + 40;
    let in_snapshot = unsafe { snap.as_mut_ptr().add(at) } as *mut f32;
    let st2 = loaded(&snap);
    assert_eq!(
        unsafe { evaluate(&st2, state.as_ptr(), in_snapshot, null_mut(), null_mut()) },
        E_OVERLAP
    );
    // The storage still holds its policy.
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), o, o.add(1), null_mut()) },
        OK
    );
    assert_eq!(
        unsafe { evaluate(&st2, state.as_ptr(), o, o.add(1), null_mut()) },
        OK
    );
    // A state inside the storage or the snapshot is only read: allowed.
    let mut st3 = loaded(&snap);
    let tail = lawer_storage_size();
    let spare = unsafe { st3.ptr().add(tail.next_multiple_of(4)) } as *mut f32;
    unsafe { spare.write(0.5) };
    unsafe { spare.add(1).write(-1.0) };
    let mut m = 0.0f32;
    assert_eq!(
        unsafe { evaluate(&st3, spare, &mut m, null_mut(), null_mut()) },
        OK
    );
}

#[test]
fn storage_overlapping_the_snapshot_or_key_is_refused() {
    let snap = fixture();
    let size = lawer_storage_size();
    // The snapshot copied into the storage buffer, past the slot's bytes but overlapping
    // what lawer_load would write.
    let mut st = Storage::new();
    let room = st.0.len();
    assert!(snap.len() > room);
    st.0[..].copy_from_slice(&snap[..room]);
    let rc = unsafe { lawer_load(st.ptr(), size, st.0.as_ptr().add(size - 1), room - size + 1) };
    assert_eq!(rc, E_OVERLAP);
    let before = st.0;
    let rc = unsafe { lawer_load(st.ptr().add(16), size, st.0.as_ptr(), room) };
    assert_eq!(rc, E_OVERLAP);
    // Found by the second re-review: the storage was marked unloaded (its first word
    // zeroed) before the overlap was seen, changing the caller's snapshot bytes.
    assert_eq!(st.0, before, "an overlapping load wrote the caller's bytes");
    // Just past the slot: no overlap (the bytes are then a truncated snapshot).
    let rc = unsafe { lawer_load(st.ptr(), size, st.0.as_ptr().add(size), room - size) };
    assert_ne!(rc, E_OVERLAP);
    // The public key inside the storage.
    let mut st = Storage::new();
    let key = st.0.as_ptr();
    let rc = unsafe { lawer_load_signed(st.ptr(), size, snap.as_ptr(), snap.len(), key) };
    assert_eq!(rc, E_OVERLAP);
    let key = test_key();
    let signed = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/signed/pendulum.lawer"
    ))
    .unwrap();
    let rc =
        unsafe { lawer_load_signed(st.ptr(), size, signed.as_ptr(), signed.len(), key.as_ptr()) };
    assert_eq!(rc, OK);
}

#[test]
fn a_length_past_the_maximum_is_refused_before_any_byte_is_read() {
    // A 16-byte buffer with a length far beyond it: the length is checked first, so nothing
    // past the 16 bytes is read (and no slice of that length is made).
    let small = [0u8; 16];
    let key = test_key();
    for len in [MAX_SNAPSHOT_LEN + 1, usize::MAX / 2, usize::MAX] {
        let mut st = Storage::new();
        let rc = unsafe { lawer_load(st.ptr(), lawer_storage_size(), small.as_ptr(), len) };
        assert_eq!(rc, E_TOO_LARGE, "len {len}");
        let rc = unsafe {
            lawer_load_signed(
                st.ptr(),
                lawer_storage_size(),
                small.as_ptr(),
                len,
                key.as_ptr(),
            )
        };
        assert_eq!(rc, E_TOO_LARGE, "len {len}");
    }
    // A length of 0, and a short one.
    let mut st = Storage::new();
    let rc = unsafe { lawer_load(st.ptr(), lawer_storage_size(), small.as_ptr(), 0) };
    assert_eq!(rc, E_TRUNCATED);
    let rc = unsafe { lawer_load(st.ptr(), lawer_storage_size(), small.as_ptr(), small.len()) };
    assert_eq!(rc, E_BAD_MAGIC);
}

#[test]
fn never_loaded_zeroed_and_unloaded_storage_is_refused() {
    let mut st = Storage::new();
    let size = lawer_storage_size();
    let state = [0.5f32, -1.0];
    let (mut m, mut s, mut w) = (0.0f32, 0.0f32, 0.0f32);
    let (mut sd, mut ad) = (0usize, 0usize);
    // Zeroed, never loaded.
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), &mut m, &mut s, &mut w) },
        E_NOT_LOADED
    );
    assert_eq!(
        unsafe { lawer_shape(st.ptr(), size, &mut sd, &mut ad) },
        E_NOT_LOADED
    );
    // Filled with any one byte value.
    for b in [0x01u8, 0x50, 0xA5, 0xFF] {
        st.0.fill(b);
        assert_eq!(
            unsafe { evaluate(&st, state.as_ptr(), &mut m, &mut s, &mut w) },
            E_NOT_LOADED
        );
    }
    // Loaded, then zeroed by the caller (as a memset before reuse would).
    let snap = fixture();
    let mut st = loaded(&snap);
    st.0.fill(0);
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), &mut m, &mut s, &mut w) },
        E_NOT_LOADED
    );
    // Loaded, then unloaded; a failed load over a loaded policy.
    let mut st = loaded(&snap);
    assert_eq!(unsafe { lawer_unload(st.ptr(), size) }, OK);
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), &mut m, &mut s, &mut w) },
        E_NOT_LOADED
    );
    let mut st = loaded(&snap);
    assert_eq!(
        unsafe { lawer_load(st.ptr(), size, snap.as_ptr(), 7) },
        E_TRUNCATED
    );
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), &mut m, &mut s, &mut w) },
        E_NOT_LOADED
    );
    // Loaded storage whose header words were changed: the magic kept, the rest not.
    let mut st = loaded(&snap);
    let word = std::mem::size_of::<usize>();
    st.0[word] ^= 1;
    assert_eq!(
        unsafe { evaluate(&st, state.as_ptr(), &mut m, &mut s, &mut w) },
        E_WRONG_STORAGE
    );
    // Copied to another address.
    let st = loaded(&snap);
    let mut copy = Storage::new();
    copy.0.copy_from_slice(&st.0);
    assert_eq!(
        unsafe { evaluate(&copy, state.as_ptr(), &mut m, &mut s, &mut w) },
        E_WRONG_STORAGE
    );
}

#[test]
fn null_pointers_are_refused() {
    let snap = fixture();
    let key = test_key();
    let size = lawer_storage_size();
    let mut st = Storage::new();
    unsafe {
        assert_eq!(
            lawer_load(null_mut(), size, snap.as_ptr(), snap.len()),
            E_NULL
        );
        assert_eq!(lawer_load(st.ptr(), size, null(), snap.len()), E_NULL);
        assert_eq!(lawer_load(st.ptr(), size, null(), 0), E_NULL);
        assert_eq!(
            lawer_load_signed(null_mut(), size, snap.as_ptr(), snap.len(), key.as_ptr()),
            E_NULL
        );
        assert_eq!(
            lawer_load_signed(st.ptr(), size, null(), snap.len(), key.as_ptr()),
            E_NULL
        );
        assert_eq!(
            lawer_load_signed(st.ptr(), size, snap.as_ptr(), snap.len(), null()),
            E_NULL
        );
        assert_eq!(lawer_unload(null_mut(), size), E_NULL);
        assert_eq!(lawer_shape(null(), size, &mut 0, &mut 0), E_NULL);
    }
    let mut st = loaded(&snap);
    let state = [0.5f32, -1.0];
    let mut m = 0.0f32;
    unsafe {
        assert_eq!(
            lawer_evaluate(
                null(),
                size,
                state.as_ptr(),
                2,
                &mut m,
                null_mut(),
                1,
                null_mut()
            ),
            E_NULL
        );
        assert_eq!(
            evaluate(&st, null(), &mut m, null_mut(), null_mut()),
            E_NULL
        );
        assert_eq!(
            evaluate(&st, state.as_ptr(), null_mut(), null_mut(), null_mut()),
            E_NULL
        );
        assert_eq!(lawer_shape(st.ptr(), size, null_mut(), &mut 0), E_NULL);
        assert_eq!(lawer_shape(st.ptr(), size, &mut 0, null_mut()), E_NULL);
        // std and kernel_weight may be NULL.
        assert_eq!(
            evaluate(&st, state.as_ptr(), &mut m, null_mut(), null_mut()),
            OK
        );
    }
}

#[test]
fn misaligned_floats_and_sizes_are_refused() {
    let snap = fixture();
    let mut st = loaded(&snap);
    let size = lawer_storage_size();
    #[repr(C, align(8))]
    struct Bytes([u8; 64]);
    let mut b = Bytes([0; 64]);
    let odd = unsafe { b.0.as_mut_ptr().add(1) };
    let state = [0.5f32, -1.0];
    let mut m = 0.0f32;
    unsafe {
        assert_eq!(
            evaluate(&st, odd as *const f32, &mut m, null_mut(), null_mut()),
            E_MISALIGNED
        );
        assert_eq!(
            evaluate(&st, state.as_ptr(), odd as *mut f32, null_mut(), null_mut()),
            E_MISALIGNED
        );
        assert_eq!(
            evaluate(&st, state.as_ptr(), &mut m, odd as *mut f32, null_mut()),
            E_MISALIGNED
        );
        assert_eq!(
            evaluate(&st, state.as_ptr(), &mut m, null_mut(), odd as *mut f32),
            E_MISALIGNED
        );
        let mut d = 0usize;
        assert_eq!(
            lawer_shape(st.ptr(), size, odd as *mut usize, &mut d),
            E_MISALIGNED
        );
        assert_eq!(
            lawer_shape(st.ptr(), size, &mut d, odd as *mut usize),
            E_MISALIGNED
        );
    }
    assert_eq!(b.0, [0; 64]);
}

#[test]
fn shape_outputs_may_not_overlap() {
    let snap = fixture();
    let mut st = loaded(&snap);
    let size = lawer_storage_size();
    let mut d = 0usize;
    let inside = st.ptr() as *mut usize;
    unsafe {
        assert_eq!(lawer_shape(st.ptr(), size, &mut d, &mut d), E_OVERLAP);
        assert_eq!(lawer_shape(st.ptr(), size, inside, &mut d), E_OVERLAP);
        let (mut s, mut a) = (0usize, 0usize);
        assert_eq!(lawer_shape(st.ptr(), size, &mut s, &mut a), OK);
        assert_eq!((s, a), (2, 1));
    }
}

#[test]
fn one_loaded_policy_evaluates_concurrently_from_several_threads() {
    let snap = fixture();
    let st = loaded(&snap);
    let states: Vec<[f32; 2]> = (0..400)
        .map(|i| [-3.1 + 0.0155 * i as f32, ((i * 7) % 23) as f32 * 0.5 - 5.5])
        .collect();
    let one = |s: &[f32; 2]| {
        let (mut m, mut d, mut w) = (0.0f32, 0.0f32, 0.0f32);
        assert_eq!(
            unsafe { evaluate(&st, s.as_ptr(), &mut m, &mut d, &mut w) },
            OK
        );
        [m, d, w]
    };
    let expected: Vec<[f32; 3]> = states.iter().map(one).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..8)
            .map(|_| scope.spawn(|| states.iter().map(one).collect::<Vec<_>>()))
            .collect();
        for h in handles {
            assert_eq!(h.join().unwrap(), expected);
        }
    });
}
