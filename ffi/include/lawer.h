/* lawer.h: the C face of lawer-runtime (crate lawer-ffi, a staticlib: liblawer_ffi.a).
 *
 * One handle-based API for every policy shape lawer makes (1 to 6 state dims, 1 to 3 action
 * dims; the shape comes from the snapshot). The caller provides the storage of a policy:
 * lawer_storage_size() bytes aligned to lawer_storage_align(), passed with its length to
 * every call. lawer_load() validates a snapshot into it (lawer_load_signed() also requires an
 * Ed25519 signature by a given public key), lawer_shape() says its dims, lawer_evaluate()
 * evaluates it. An f32 snapshot and a fixed-point one (lawer compact --quantize: integer
 * arithmetic per support point, for cores without an FPU) load and evaluate through the same
 * calls; the header flag of the snapshot says which. The policy evaluates straight from the snapshot bytes (in flash, say): they
 * must stay valid and unchanged while the storage is used, and the caller must not write the
 * storage between lawer_load() and lawer_unload(). Nothing allocates.
 *
 * Every function returns LAWER_OK (0) or one of the negative codes below; misuse the library
 * can detect (NULL, storage too small, misaligned, never loaded, copied to another address,
 * wrong state or action length) is a code, never undefined behaviour. The codes are defined
 * once, in ffi/src/codes.rs; a test checks this header against them.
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
#define LAWER_E_MISALIGNED (-5)          /* the storage is not aligned to lawer_storage_align() */
#define LAWER_E_WRONG_STORAGE (-6)       /* the storage was loaded at another address (copied or moved) */
#define LAWER_E_SHAPE (-7)               /* state or action length differs from the loaded policy's dims */
#define LAWER_E_UNSUPPORTED_SHAPE (-8)   /* the snapshot's dims are outside 1..=6 state x 1..=3 action */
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

/* Bytes of storage a policy needs, whatever its shape. */
size_t lawer_storage_size(void);

/* Alignment, in bytes, the storage needs. */
size_t lawer_storage_align(void);

/* Validates the snapshot_len bytes at snapshot into storage (storage_len bytes). Returns
 * LAWER_OK, LAWER_E_NULL, LAWER_E_STORAGE_SIZE, LAWER_E_MISALIGNED, LAWER_E_UNSUPPORTED_SHAPE
 * or a snapshot error (-10 and below); on any error the storage holds no policy. The
 * snapshot must stay valid and unchanged while the storage is used. */
int32_t lawer_load(void *storage, size_t storage_len, const uint8_t *snapshot,
                   size_t snapshot_len);

/* lawer_load() for a snapshot that must be signed by public_key (32 bytes, Ed25519):
 * additionally LAWER_E_UNSIGNED, LAWER_E_OTHER_KEY or LAWER_E_SIGNATURE. The signature is
 * checked before the payload is decoded. */
int32_t lawer_load_signed(void *storage, size_t storage_len, const uint8_t *snapshot,
                          size_t snapshot_len, const uint8_t *public_key);

/* Writes the loaded policy's state and action dims. Returns LAWER_OK, LAWER_E_NULL,
 * LAWER_E_STORAGE_SIZE, LAWER_E_MISALIGNED, LAWER_E_NOT_LOADED or LAWER_E_WRONG_STORAGE. */
int32_t lawer_shape(const void *storage, size_t storage_len, size_t *state_dim,
                    size_t *action_dim);

/* Evaluates the policy at state (state_len floats, the policy's state dims): writes the mean
 * action and its std (action_len floats each, the policy's action dims) and the total kernel
 * weight (below e^-cutoff: no support point near; the answer comes from the nearest ones).
 * std and kernel_weight may be NULL. Returns LAWER_OK, LAWER_E_NULL, LAWER_E_STORAGE_SIZE,
 * LAWER_E_MISALIGNED, LAWER_E_NOT_LOADED, LAWER_E_WRONG_STORAGE, LAWER_E_SHAPE or
 * LAWER_E_STATE (a NaN or infinite state component). */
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

/* Marks the storage as holding no policy. Returns LAWER_OK, LAWER_E_NULL,
 * LAWER_E_STORAGE_SIZE or LAWER_E_MISALIGNED. */
int32_t lawer_unload(void *storage, size_t storage_len);

/* A NUL-terminated description of an error code; never NULL. */
const char *lawer_error_message(int32_t code);

#ifdef __cplusplus
}
#endif

#endif /* LAWER_H */
