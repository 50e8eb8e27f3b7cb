/* lawer.h: the C face of lawer-runtime (crate lawer-ffi, a staticlib: liblawer_ffi.a).
 *
 * One handle-based API for every policy shape lawer makes (1 to 6 state dims, 1 to 3 action
 * dims; the shape comes from the snapshot). The caller provides the storage of a policy:
 * lawer_storage_size() bytes aligned to lawer_storage_align(), passed with its length to
 * every call. lawer_load() validates a snapshot into it (lawer_load_signed() also requires an
 * Ed25519 signature by a given public key), lawer_shape() says its dims, lawer_evaluate()
 * evaluates it. An f32 snapshot and a fixed-point one (lawer compact --quantize: integer
 * arithmetic per support point, for cores without an FPU) load and evaluate through the same
 * calls; the header flag of the snapshot says which. The policy evaluates straight from the
 * snapshot bytes (in flash, say). Nothing allocates, nothing panics, no function keeps any
 * state outside the storage it is given. Every function returns LAWER_OK (0) or one of the
 * negative codes below, defined once in ffi/src/codes.rs (a test checks this header against
 * them).
 *
 * DETECTED: refused with a code; a refused call writes no output, and a load refused after
 * the storage checks writes only the storage's "unloaded" mark
 *   - a required pointer that is NULL: LAWER_E_NULL (std and kernel_weight may be NULL);
 *   - storage_len < lawer_storage_size(): LAWER_E_STORAGE_SIZE;
 *   - storage not aligned to lawer_storage_align(), or a float or size_t pointer not
 *     aligned for its type: LAWER_E_MISALIGNED;
 *   - snapshot_len over 16 MiB (the format's maximum), or so large that the snapshot would
 *     run past the end of the address space: LAWER_E_TOO_LARGE, before any byte is read;
 *   - buffers that overlap (their address ranges compared as integers, before anything is
 *     read or written): LAWER_E_OVERLAP. No output (mean, std, kernel_weight, state_dim,
 *     action_dim) may share a byte with another output, the state, the storage's first
 *     lawer_storage_size() bytes or the snapshot bytes the policy was loaded from; the
 *     storage being loaded may not share a byte with the snapshot or the public key. Inputs
 *     may overlap each other (the state may lie in the snapshot, say): they are only read;
 *   - storage whose first words do not hold the magic: LAWER_E_NOT_LOADED. That is storage
 *     never given to lawer_load*() (zeroed, or any bytes not starting with the magic word),
 *     storage after lawer_unload(), and storage whose last load failed after the storage
 *     checks;
 *   - storage that holds the magic but not the check word lawer_load*() computed from the
 *     storage's own address, shape and snapshot address and length: LAWER_E_WRONG_STORAGE
 *     (loaded storage copied or moved elsewhere, its header words overwritten);
 *   - a state_len or action_len that is not the loaded policy's dims: LAWER_E_SHAPE;
 *   - a NaN or infinite state component: LAWER_E_STATE;
 *   - a bad, unsupported or wrongly signed snapshot: its own code (-8, -10 and below).
 *
 * NOT DETECTED: the caller's duty; breaking one is undefined behaviour
 *   - every non-NULL pointer points to as many readable (inputs) or writable (outputs, the
 *     storage) bytes as its length says: a pointer to a smaller or freed buffer is not caught
 *     (only its address and the length are checked, never what lies there);
 *   - the snapshot bytes stay valid and unchanged while the storage holds the policy
 *     (until lawer_unload(), a reload, or the storage's end); the policy reads them in place;
 *   - the caller does not write the storage between lawer_load*() and lawer_unload(); the
 *     magic and check word are a guard against accidents, not a proof. Storage that held a
 *     loaded policy and was then freed, went out of scope or was reused without
 *     lawer_unload() (stack storage at the same address in a later call frame, say) may
 *     still hold the magic and a valid check word, and is then taken for loaded: call
 *     lawer_unload() (or zero the storage) before its memory is released or reused. Bytes
 *     forged to hold the magic and a matching check word are taken for loaded too;
 *   - no call writes storage (lawer_load*, lawer_unload) while another call uses the same
 *     storage (see THREADS AND INTERRUPTS).
 *
 * THREADS AND INTERRUPTS
 *   Every function is reentrant: it uses no global or static mutable state (on x86 and
 *   aarch64 hosts the SHA-2 and Ed25519 code caches a CPU-feature probe in an atomic), takes
 *   no lock and only reads or writes the buffers it is given, so it may be called from any
 *   thread or interrupt handler, and calls on different storage may run at the same time.
 *   lawer_evaluate() and lawer_shape() only read the storage and the snapshot bytes (and the
 *   state) and write only their own outputs: one loaded policy may be evaluated from several
 *   threads or interrupt handlers at once, each with its own output buffers, while no
 *   lawer_load*() or lawer_unload() of that storage runs. lawer_load*() and lawer_unload()
 *   write the storage (not atomically): running either while any other call uses the same
 *   storage is a data race, and LAWER_E_NOT_LOADED is no synchronisation. Publish a load to
 *   other threads with a happens-before edge (a mutex, a release store read with acquire,
 *   creating the thread after the load); against an interrupt handler, load before enabling
 *   it, mask it around a reload, or load into a second storage and switch a pointer. One
 *   snapshot may back several storages at once: it is only read.
 *
 * MEMORY
 *   Storage: lawer_storage_size() bytes (652 on thumbv7em-none-eabihf in this version, 832
 *   on x86-64) aligned to lawer_storage_align() (4 there, 8 on 64-bit hosts); only its first
 *   lawer_storage_size() bytes are used. The snapshot needs no alignment; the state, mean,
 *   std and kernel_weight pointers need float alignment, state_dim and action_dim size_t
 *   alignment. Stack, measured on a Cortex-M4F by ffi/tests/stack/run.sh (the
 *   thumbv7em-none-eabihf release staticlib): lawer_load() about 4.4 KiB (f32 snapshot;
 *   3.9 KiB fixed point), lawer_load_signed() about 11 KiB (the Ed25519 verification),
 *   lawer_evaluate() about 0.7 KiB (f32; 1.3 KiB fixed point), lawer_shape() under 0.2 KiB.
 *   Other targets and compilers differ: measure on yours.
 */
#ifndef LAWER_H
#define LAWER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define LAWER_OK 0                        /* ok */
#define LAWER_E_NULL (-1)                /* a required pointer is NULL */
#define LAWER_E_NOT_LOADED (-2)          /* the storage holds no loaded policy */
#define LAWER_E_STATE (-3)               /* the state has a NaN or infinite component */
#define LAWER_E_STORAGE_SIZE (-4)        /* the storage is smaller than lawer_storage_size() */
#define LAWER_E_MISALIGNED (-5)          /* the storage is not aligned to lawer_storage_align(), or a float or size_t pointer for its type */
#define LAWER_E_WRONG_STORAGE (-6)       /* the storage's check word does not match: copied or moved from where it was loaded, or its header overwritten */
#define LAWER_E_SHAPE (-7)               /* state or action length differs from the loaded policy's dims */
#define LAWER_E_UNSUPPORTED_SHAPE (-8)   /* the snapshot's dims are not among the shapes this library was built with (the full build: 1..=6 state x 1..=3 action) */
#define LAWER_E_OVERLAP (-9)             /* an output overlaps another buffer of the call, or the storage overlaps the snapshot or key */
#define LAWER_E_TRUNCATED (-10)          /* truncated snapshot */
#define LAWER_E_BAD_MAGIC (-11)          /* bad magic (not a lawer snapshot) */
#define LAWER_E_VERSION (-12)            /* unknown snapshot format version (format 1: convert with lawer upgrade) */
#define LAWER_E_TRAILING (-13)           /* trailing bytes after the snapshot */
#define LAWER_E_CRC (-14)                /* checksum mismatch (corrupt snapshot) */
#define LAWER_E_DECODE (-15)             /* payload could not be decoded */
#define LAWER_E_TASK (-16)               /* unknown task */
#define LAWER_E_DIMENSION (-17)          /* dimension out of range */
#define LAWER_E_ARRAY_LENGTH (-18)       /* array length disagrees with the dims */
#define LAWER_E_NON_FINITE (-19)         /* NaN or infinite number in the snapshot */
#define LAWER_E_NON_POSITIVE (-20)       /* non-positive bandwidth, ridge, cut-off, sigma_init or alpha0 */
#define LAWER_E_BOUNDS (-21)             /* action bounds not ordered */
#define LAWER_E_FLAGS (-24)              /* unsupported snapshot header flags */
#define LAWER_E_TOO_LARGE (-25)          /* snapshot larger than the format's maximum (16 MiB) */
#define LAWER_E_GRID (-26)               /* malformed index grid */
#define LAWER_E_CELL_BOUNDS (-27)        /* index cell table does not run from 0 to the number of points */
#define LAWER_E_CELL_ORDER (-28)         /* index cell table decreases */
#define LAWER_E_POINT_CELL (-30)         /* a support point lies outside its index cell */
#define LAWER_E_IDENTITY (-31)           /* snapshot identity too long */
#define LAWER_E_UNSIGNED (-32)           /* lawer_load_signed was given an unsigned snapshot */
#define LAWER_E_OTHER_KEY (-33)          /* snapshot signed by another key than the trusted one */
#define LAWER_E_SIGNATURE (-34)          /* signature does not verify: the snapshot was changed after signing */
#define LAWER_E_SCALE (-35)              /* fixed-point snapshot: a scale is out of the range its integer arithmetic allows */
#define LAWER_E_CODE_RANGE (-36)         /* fixed-point snapshot: a support point's code lies outside the grid */
#define LAWER_E_UNSUPPORTED_KIND (-37)   /* this library was built without the snapshot's kind (f32 or fixed point: cargo features f32, fixed-point) */
#define LAWER_E_NO_VERIFIER (-38)        /* this library was built without the signature verifier (cargo feature signature) */
#define LAWER_E_SELFTEST_IDENTITY (-39)  /* self-test: the loaded snapshot is not the one the golden vectors were made from */
#define LAWER_E_SELFTEST_MISMATCH (-40)  /* self-test: an output at a golden state is out of tolerance */
#define LAWER_E_GOLDEN (-41)             /* self-test: the golden vectors are malformed (a NULL array, no states, or dims other than the policy's) */

/* The header's version; lawer_version() is the library's. */
#define LAWER_VERSION "0.1.0"

/* Storage for a policy of any shape in the full build (lawer_storage_size() and
 * lawer_storage_align() of a library built with every shape; one built with fewer needs at
 * most this), for static allocation in C99, C11 and C++:
 *     static lawer_storage_t policy;
 *     lawer_load(&policy, sizeof policy, snapshot, snapshot_len);
 * Checked against the functions by ffi's tests (64-bit host) and the C firmware (32-bit). */
#if UINTPTR_MAX > 0xFFFFFFFFu
#define LAWER_STORAGE_SIZE 832
#define LAWER_STORAGE_ALIGN 8
#else
#define LAWER_STORAGE_SIZE 652
#define LAWER_STORAGE_ALIGN 4
#endif
/* LAWER_STORAGE_SIZE bytes aligned as the storage needs (its widest member is a pointer). */
typedef union lawer_storage_t {
    uint8_t bytes[LAWER_STORAGE_SIZE];
    uintptr_t align_pointer;
    uint32_t align_u32;
    float align_float;
} lawer_storage_t;

/* What lawer_info() writes of a loaded policy. */
typedef struct lawer_info_t {
    uint8_t content_digest[32]; /* SHA-256 of content flags and payload: its identity */
    uint32_t format;            /* snapshot format version */
    uint32_t support_points;    /* M */
    float cutoff;               /* kernel cut-off d^2 */
    uint8_t state_dim;
    uint8_t action_dim;
    uint8_t fixed_point;        /* 1: fixed point, 0: f32 */
    uint8_t reserved;
} lawer_info_t;

/* Golden vectors for lawer_selftest(): `lawer golden SNAPSHOT --out DIR` writes DIR/golden.h,
 * whose LAWER_GOLDEN_INIT fills one: const lawer_golden_t g = LAWER_GOLDEN_INIT; */
typedef struct lawer_golden_t {
    const uint8_t *digest;      /* 32 bytes: the content digest of the snapshot */
    size_t count;               /* golden states */
    size_t state_dim;
    size_t action_dim;
    const float *states;        /* count * state_dim, row-major */
    const float *mean;          /* count * action_dim */
    const float *std;           /* count * action_dim */
    const float *kernel_weight; /* count */
    const float *action_range;  /* action_dim: high - low */
    const float *tolerance;     /* 3: mean (fraction of the range), std, kernel weight (relative) */
} lawer_golden_t;

/* Bytes of storage a policy needs, whatever its shape. */
size_t lawer_storage_size(void);

/* Alignment, in bytes, the storage needs. */
size_t lawer_storage_align(void);

/* Validates the snapshot_len bytes at snapshot into storage (storage_len bytes). Checks, in
 * this order: storage (LAWER_E_NULL, LAWER_E_STORAGE_SIZE, LAWER_E_MISALIGNED), storage
 * overlapping the snapshot (LAWER_E_OVERLAP, with nothing written); then the storage is
 * marked unloaded, and snapshot NULL (LAWER_E_NULL), snapshot_len (LAWER_E_TOO_LARGE), then
 * the bytes:
 * LAWER_E_UNSUPPORTED_SHAPE or a snapshot error (-10 and below). Returns LAWER_OK or the
 * first failing check's code; on any error after the storage checks the storage holds no
 * policy. The snapshot must stay valid and unchanged while the storage holds the policy.
 * Writes the storage: not while another call uses it. */
int32_t lawer_load(void *storage, size_t storage_len, const uint8_t *snapshot,
                   size_t snapshot_len);

/* lawer_load() for a snapshot that must be signed by public_key (32 bytes, Ed25519): also
 * LAWER_E_NULL for a NULL key, LAWER_E_OVERLAP for a key inside the storage, and
 * LAWER_E_UNSIGNED, LAWER_E_OTHER_KEY or LAWER_E_SIGNATURE. The signature is checked before
 * the payload is decoded. */
int32_t lawer_load_signed(void *storage, size_t storage_len, const uint8_t *snapshot,
                          size_t snapshot_len, const uint8_t *public_key);

/* Writes the loaded policy's state and action dims. Checks, in this order: the storage (as
 * lawer_evaluate()), state_dim or action_dim NULL (LAWER_E_NULL) or misaligned
 * (LAWER_E_MISALIGNED), overlap (LAWER_E_OVERLAP: the two the same, or inside the storage or
 * snapshot). Returns LAWER_OK or the first failing check's code; on an error nothing is
 * written. Only reads the storage: may run concurrently with other reads of it. */
int32_t lawer_shape(const void *storage, size_t storage_len, size_t *state_dim,
                    size_t *action_dim);

/* Evaluates the policy at state (state_len floats, the policy's state dims): writes the mean
 * action and its std (action_len floats each, the policy's action dims) and the total kernel
 * weight (below e^-cutoff: no support point near; the answer comes from the nearest ones).
 * std and kernel_weight may be NULL. Checks, in this order: the storage (LAWER_E_NULL,
 * LAWER_E_STORAGE_SIZE, LAWER_E_MISALIGNED, LAWER_E_NOT_LOADED, LAWER_E_WRONG_STORAGE),
 * state or mean NULL (LAWER_E_NULL), a float pointer misaligned (LAWER_E_MISALIGNED), the
 * lengths (LAWER_E_SHAPE), overlap (LAWER_E_OVERLAP: mean, std and kernel_weight must share
 * no byte with each other, the state, the storage or the snapshot), then the state's values
 * (LAWER_E_STATE: a NaN or infinite component). Returns LAWER_OK or the first failing
 * check's code; on an error no output is written. Reads the storage, the snapshot bytes and
 * the state, writes only the outputs: one policy may be evaluated concurrently (threads,
 * interrupt handlers) with separate outputs while nothing reloads or unloads it. */
int32_t lawer_evaluate(const void *storage, size_t storage_len, const float *state,
                       size_t state_len, float *mean, float *std, size_t action_len,
                       float *kernel_weight);

/* Cost bound of lawer_evaluate(), for any finite state, far from the data included: with
 * cells and points the loaded snapshot's worst case (the most cells of the index one
 * evaluation visits and support points it reads, as lawer inspect prints it; lawer-runtime's
 * Policy::worst_case), an f32 snapshot on a Cortex-M4F (hardware float) takes at most
 *     6000 + 250 * cells + 250 * points  instructions
 * (instructions, not cycles; soft float on a Cortex-M3: 50000 + 2500 * cells + 8000 * points;
 * a fixed-point snapshot on the M3: 20000 + 250 * cells + 400 * points). The constants are
 * measured and checked in CI by the Rust firmware, which evaluates a sweep of over 10,000
 * states through the same runtime: tests/firmware/src/sweep.rs, docs/firmware.md
 * "Worst case". */

/* Marks the storage as holding no policy (a later lawer_evaluate() or lawer_shape() gives
 * LAWER_E_NOT_LOADED); call it before the storage's memory is freed or reused. Returns
 * LAWER_OK, LAWER_E_NULL, LAWER_E_STORAGE_SIZE or LAWER_E_MISALIGNED. Writes the storage:
 * not while another call uses it. */
int32_t lawer_unload(void *storage, size_t storage_len);

/* The library's version, NUL-terminated (a static string). */
const char *lawer_version(void);

/* Writes what identifies the loaded policy (content digest, snapshot format, support points,
 * cut-off, dims, kind) to info. The storage checks of lawer_evaluate(), then info NULL
 * (LAWER_E_NULL), misaligned or overlapping the storage or snapshot. */
int32_t lawer_info(const void *storage, size_t storage_len, lawer_info_t *info);

/* The golden self-test of the loaded policy (docs/selftest.md): its content digest against
 * golden->digest (LAWER_E_SELFTEST_IDENTITY), then every golden state evaluated and compared
 * within golden->tolerance (LAWER_E_SELFTEST_MISMATCH, the first failing state's index in
 * failed_index unless NULL). LAWER_E_GOLDEN for a NULL array, no states or other dims. */
int32_t lawer_selftest(const void *storage, size_t storage_len, const lawer_golden_t *golden,
                       size_t *failed_index);

/* A NUL-terminated description of an error code (a static string); never NULL. */
const char *lawer_error_message(int32_t code);

#ifdef __cplusplus
}
#endif

#endif /* LAWER_H */
