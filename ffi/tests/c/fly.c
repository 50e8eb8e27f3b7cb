/* A small C program on lawer.h: loads a pendulum snapshot into its own storage and prints
 * the policy's output for each "theta omega" line read from stdin. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "lawer.h"

static _Alignas(64) uint8_t storage[64 * 1024];
static uint8_t snapshot[1 << 20];

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: fly SNAPSHOT < states\n"); return 2; }
    if (lawer_p2x1_storage_size() > sizeof storage || 64 % lawer_p2x1_storage_align() != 0) {
        fprintf(stderr, "storage too small\n"); return 1;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) { perror(argv[1]); return 2; }
    size_t len = fread(snapshot, 1, sizeof snapshot, f);
    fclose(f);

    float s[2] = {0.0f, 0.0f}, mean, std, weight;
    /* Error paths: storage never loaded, truncated bytes, too small storage. */
    if (lawer_p2x1_evaluate(storage, s, &mean, &std, &weight) != LAWER_E_NOT_LOADED) return 3;
    if (lawer_p2x1_load(storage, sizeof storage, snapshot, 7) != LAWER_E_TRUNCATED) return 4;
    if (lawer_p2x1_load(storage, 16, snapshot, len) != LAWER_E_ARGUMENT) return 5;
    if (lawer_p4x1_load(storage, sizeof storage, snapshot, len) != LAWER_E_DIMS_MISMATCH) return 6;

    int rc = lawer_p2x1_load(storage, sizeof storage, snapshot, len);
    if (rc != LAWER_OK) { fprintf(stderr, "load: %s\n", lawer_error_message(rc)); return 2; }
    while (scanf("%f %f", &s[0], &s[1]) == 2) {
        rc = lawer_p2x1_evaluate(storage, s, &mean, &std, &weight);
        if (rc != LAWER_OK) { fprintf(stderr, "evaluate: %s\n", lawer_error_message(rc)); return 1; }
        printf("%.9g %.9g %.9g\n", mean, std, weight);
    }
    return 0;
}
