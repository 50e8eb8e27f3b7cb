/* lawer.h: the C face of lawer-runtime (crate lawer-ffi, a staticlib: liblawer_ffi.a).
 *
 * The caller provides the storage of a policy: ask lawer_<dims>_storage_size() and
 * lawer_<dims>_storage_align(), hand such a buffer to lawer_<dims>_load() together with the
 * snapshot bytes, then call lawer_<dims>_evaluate(). <dims> is state x action dims:
 * p2x1 (pendulum), p4x1 (acrobot), p4x2 (puddle-2d), p6x3 (puddle-3d). The policy evaluates
 * straight from the snapshot bytes (in flash, say): they must stay valid and unchanged for as
 * long as the storage is used. Nothing allocates. Every function returns LAWER_OK (0)
 * or a negative code; lawer_error_message() describes a code.
 */
#ifndef LAWER_H
#define LAWER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define LAWER_OK 0
#define LAWER_E_ARGUMENT (-1)      /* null pointer, storage too small or misaligned */
#define LAWER_E_NOT_LOADED (-2)    /* evaluate on storage without a loaded policy */
#define LAWER_E_STATE (-3)         /* NaN or infinite state component */
#define LAWER_E_TRUNCATED (-10)
#define LAWER_E_BAD_MAGIC (-11)
#define LAWER_E_VERSION (-12)
#define LAWER_E_TRAILING (-13)
#define LAWER_E_CRC (-14)
#define LAWER_E_DECODE (-15)
#define LAWER_E_TASK (-16)
#define LAWER_E_DIMENSION (-17)
#define LAWER_E_ARRAY_LENGTH (-18)
#define LAWER_E_NON_FINITE (-19)
#define LAWER_E_NON_POSITIVE (-20)
#define LAWER_E_BOUNDS (-21)
#define LAWER_E_DIMS_MISMATCH (-22)
#define LAWER_E_FLAGS (-24)           /* header flags this build does not support */
#define LAWER_E_TOO_LARGE (-25)       /* more bytes than the format's maximum (16 MiB) */
#define LAWER_E_GRID (-26)            /* malformed index grid */
#define LAWER_E_CELL_BOUNDS (-27)     /* index cell table does not run from 0 to M */
#define LAWER_E_CELL_ORDER (-28)      /* index cell table decreases */
#define LAWER_E_UNKNOWN (-29)         /* an error this header does not name */
#define LAWER_E_POINT_CELL (-30)      /* a support point outside its index cell */
#define LAWER_E_IDENTITY (-31)        /* identity string too long */
#define LAWER_E_UNSIGNED (-32)        /* a verifying load was given an unsigned snapshot */
#define LAWER_E_OTHER_KEY (-33)       /* signed by another key than the trusted one */
#define LAWER_E_SIGNATURE (-34)       /* signature does not verify: changed after signing */

/* A NUL-terminated description of an error code; never NULL. */
const char *lawer_error_message(int32_t code);

#define LAWER_DECLARE(dims)                                                                  \
    size_t lawer_##dims##_storage_size(void);                                                \
    size_t lawer_##dims##_storage_align(void);                                               \
    int32_t lawer_##dims##_load(void *storage, size_t storage_len, const uint8_t *snapshot, \
                                size_t len);                                                 \
    int32_t lawer_##dims##_evaluate(const void *storage, const float *state, float *mean,   \
                                    float *std, float *kernel_weight);

LAWER_DECLARE(p2x1)
LAWER_DECLARE(p4x1)
LAWER_DECLARE(p4x2)
LAWER_DECLARE(p6x3)

#undef LAWER_DECLARE

#ifdef __cplusplus
}
#endif

#endif /* LAWER_H */
