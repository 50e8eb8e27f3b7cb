/* Every error code of lawer.h, from C: API misuse on the pendulum fixture, then one line of
 * stdin per prepared snapshot, "EXPECTED PATH [signed]", loaded (signed ones against the key
 * in argv[2]) and compared with EXPECTED. Prints "ok CODE" for each code it saw as expected;
 * exits non-zero on the first surprise. Usage: api FIXTURE KEY.pub < cases */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "lawer.h"

static _Alignas(16) uint8_t storage[4096];
static _Alignas(16) uint8_t copy[4096];

static int expect(const char *what, int32_t got, int32_t want) {
    if (got != want) {
        fprintf(stderr, "%s: got %d (%s), expected %d (%s)\n", what, got, lawer_error_message(got),
                want, lawer_error_message(want));
        exit(1);
    }
    printf("ok %d\n", got);
    return 0;
}

static uint8_t *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); exit(2); }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *b = malloc(n > 0 ? (size_t)n : 1);
    *len = fread(b, 1, (size_t)n, f);
    fclose(f);
    return b;
}

static void read_key(const char *path, uint8_t key[32]) {
    size_t n;
    uint8_t *hex = read_file(path, &n);
    for (int i = 0; i < 32; i++) {
        unsigned v;
        if (sscanf((const char *)hex + 2 * i, "%2x", &v) != 1) { fprintf(stderr, "bad key\n"); exit(2); }
        key[i] = (uint8_t)v;
    }
    free(hex);
}

int main(int argc, char **argv) {
    if (argc != 3) { fprintf(stderr, "usage: api FIXTURE KEY.pub < cases\n"); return 2; }
    size_t size = lawer_storage_size(), align = lawer_storage_align();
    if (size > sizeof storage || 16 % align != 0) { fprintf(stderr, "storage too small\n"); return 1; }
    size_t len;
    uint8_t *fixture = read_file(argv[1], &len);
    uint8_t key[32];
    read_key(argv[2], key);
    float s[2] = {0.5f, -1.0f}, mean[1], sd[1], w;
    size_t sdim = 0, adim = 0;

    /* Misuse: every call refuses instead of misbehaving. */
    expect("evaluate before any load", lawer_evaluate(storage, size, s, 2, mean, sd, 1, &w), LAWER_E_NOT_LOADED);
    expect("load into NULL", lawer_load(NULL, size, fixture, len), LAWER_E_NULL);
    expect("load from NULL", lawer_load(storage, size, NULL, len), LAWER_E_NULL);
    expect("storage too small", lawer_load(storage, size - 1, fixture, len), LAWER_E_STORAGE_SIZE);
    expect("misaligned storage", lawer_load(storage + 1, size, fixture, len), LAWER_E_MISALIGNED);
    expect("signed load without a key", lawer_load_signed(storage, size, fixture, len, NULL), LAWER_E_NULL);
    expect("load", lawer_load(storage, size, fixture, len), LAWER_OK);
    expect("shape", lawer_shape(storage, size, &sdim, &adim), LAWER_OK);
    if (sdim != 2 || adim != 1) { fprintf(stderr, "shape %zu x %zu\n", sdim, adim); return 1; }
    expect("shape into NULL", lawer_shape(storage, size, NULL, &adim), LAWER_E_NULL);
    expect("evaluate", lawer_evaluate(storage, size, s, 2, mean, sd, 1, &w), LAWER_OK);
    expect("evaluate, std and weight NULL", lawer_evaluate(storage, size, s, 2, mean, NULL, 1, NULL), LAWER_OK);
    expect("evaluate with 3 state floats", lawer_evaluate(storage, size, s, 3, mean, sd, 1, &w), LAWER_E_SHAPE);
    expect("evaluate with 2 action floats", lawer_evaluate(storage, size, s, 2, mean, sd, 2, &w), LAWER_E_SHAPE);
    expect("evaluate into NULL", lawer_evaluate(storage, size, s, 2, NULL, sd, 1, &w), LAWER_E_NULL);
    expect("evaluate with a short storage length", lawer_evaluate(storage, 8, s, 2, mean, sd, 1, &w), LAWER_E_STORAGE_SIZE);
    expect("evaluate misaligned", lawer_evaluate(storage + 4, size, s, 2, mean, sd, 1, &w), LAWER_E_MISALIGNED);
    expect("mean overlapping the state", lawer_evaluate(storage, size, s, 2, s + 1, NULL, 1, NULL), LAWER_E_OVERLAP);
    expect("std overlapping mean", lawer_evaluate(storage, size, s, 2, mean, mean, 1, NULL), LAWER_E_OVERLAP);
    expect("mean inside the storage", lawer_evaluate(storage, size, s, 2, (float *)(void *)storage, NULL, 1, NULL), LAWER_E_OVERLAP);
    expect("shape outputs the same", lawer_shape(storage, size, &sdim, &sdim), LAWER_E_OVERLAP);
    expect("float pointer misaligned", lawer_evaluate(storage, size, s, 2, (float *)(void *)(copy + 2), NULL, 1, NULL), LAWER_E_MISALIGNED);
    expect("a length past 16 MiB, nothing read", lawer_load(copy, size, fixture, (size_t)1 << 30), LAWER_E_TOO_LARGE);
    expect("storage overlapping the snapshot", lawer_load(copy, size, copy + 8, 64), LAWER_E_OVERLAP);
    expect("a key inside the storage", lawer_load_signed(copy, size, fixture, len, copy), LAWER_E_OVERLAP);
    if (s[0] != 0.5f || s[1] != -1.0f) { fprintf(stderr, "a refused call wrote the state\n"); return 1; }
    float nan_state[2] = {NAN, 0.0f};
    expect("NaN state", lawer_evaluate(storage, size, nan_state, 2, mean, sd, 1, &w), LAWER_E_STATE);
    /* Identity and the golden self-test, on one state whose outputs this call computed. */
    lawer_info_t info;
    expect("info", lawer_info(storage, size, &info), LAWER_OK);
    if (info.format != 2 || info.state_dim != 2 || info.action_dim != 1 || info.fixed_point != 0 ||
        info.support_points == 0 || !(info.cutoff > 0.0f)) { fprintf(stderr, "info\n"); return 1; }
    expect("info into NULL", lawer_info(storage, size, NULL), LAWER_E_NULL);
    if (strcmp(lawer_version(), LAWER_VERSION) != 0) { fprintf(stderr, "version\n"); return 1; }
    float g_mean[1], g_std[1], g_w[1], range[1] = {4.0f}, tol[3] = {2e-5f, 1e-4f, 1e-4f};
    expect("evaluate for golden", lawer_evaluate(storage, size, s, 2, g_mean, g_std, 1, g_w), LAWER_OK);
    lawer_golden_t golden = {info.content_digest, 1, 2, 1, s, g_mean, g_std, g_w, range, tol};
    size_t failed = 99;
    expect("self-test", lawer_selftest(storage, size, &golden, &failed), LAWER_OK);
    g_mean[0] += 0.01f;
    expect("self-test, a mean moved", lawer_selftest(storage, size, &golden, &failed), LAWER_E_SELFTEST_MISMATCH);
    if (failed != 0) { fprintf(stderr, "failed index %zu\n", failed); return 1; }
    g_mean[0] -= 0.01f;
    uint8_t other[32];
    memcpy(other, info.content_digest, 32);
    other[5] ^= 1;
    golden.digest = other;
    expect("self-test of another snapshot", lawer_selftest(storage, size, &golden, NULL), LAWER_E_SELFTEST_IDENTITY);
    golden.digest = info.content_digest;
    golden.state_dim = 3;
    expect("self-test, other dims", lawer_selftest(storage, size, &golden, NULL), LAWER_E_GOLDEN);
    golden.state_dim = 2;
    golden.std = NULL;
    expect("self-test, a NULL array", lawer_selftest(storage, size, &golden, NULL), LAWER_E_GOLDEN);
    memcpy(copy, storage, size);
    expect("storage copied elsewhere", lawer_evaluate(copy, size, s, 2, mean, sd, 1, &w), LAWER_E_WRONG_STORAGE);
    expect("unload", lawer_unload(storage, size), LAWER_OK);
    expect("evaluate after unload", lawer_evaluate(storage, size, s, 2, mean, sd, 1, &w), LAWER_E_NOT_LOADED);
    expect("a failed load leaves it unloaded", lawer_load(storage, size, fixture, 7), LAWER_E_TRUNCATED);
    expect("shape of unloaded storage", lawer_shape(storage, size, &sdim, &adim), LAWER_E_NOT_LOADED);
    if (strcmp(lawer_error_message(12345), "unknown error code") != 0) return 1;

    /* Prepared snapshots, one per snapshot error. */
    int want;
    char path[4096], mode[16];
    while (scanf("%d %4095s %15s", &want, path, mode) == 3) {
        size_t n;
        uint8_t *b = read_file(path, &n);
        int32_t got = strcmp(mode, "signed") == 0 ? lawer_load_signed(storage, size, b, n, key)
                                                  : lawer_load(storage, size, b, n);
        expect(path, got, want);
        if (got == LAWER_OK) {
            expect("evaluate", lawer_evaluate(storage, size, s, 2, mean, sd, 1, &w), LAWER_OK);
        } else {
            expect("rejected load leaves no policy",
                   lawer_evaluate(storage, size, s, 2, mean, sd, 1, &w), LAWER_E_NOT_LOADED);
        }
        free(b);
    }
    free(fixture);
    return 0;
}
