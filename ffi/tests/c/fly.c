/* A small C program on lawer.h: loads a snapshot into its own storage and prints the
 * policy's output for each line of state values read from stdin (the shape comes from the
 * snapshot). */
#include <stdio.h>
#include <stdlib.h>
#include "lawer.h"

static _Alignas(16) uint8_t storage[4096];
static uint8_t snapshot[1 << 20];

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: fly SNAPSHOT < states\n"); return 2; }
    size_t size = lawer_storage_size();
    if (size > sizeof storage || 16 % lawer_storage_align() != 0) {
        fprintf(stderr, "storage too small\n"); return 1;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) { perror(argv[1]); return 2; }
    size_t len = fread(snapshot, 1, sizeof snapshot, f);
    fclose(f);
    int rc = lawer_load(storage, size, snapshot, len);
    if (rc != LAWER_OK) { fprintf(stderr, "load: %s\n", lawer_error_message(rc)); return 2; }
    size_t sdim, adim;
    lawer_shape(storage, size, &sdim, &adim);
    float s[6], mean[3], std[3], weight;
    for (;;) {
        for (size_t k = 0; k < sdim; k++) {
            if (scanf("%f", &s[k]) != 1) return 0;
        }
        rc = lawer_evaluate(storage, size, s, sdim, mean, std, adim, &weight);
        if (rc != LAWER_OK) { fprintf(stderr, "evaluate: %s\n", lawer_error_message(rc)); return 1; }
        for (size_t k = 0; k < adim; k++) printf("%.9g %.9g ", mean[k], std[k]);
        printf("%.9g\n", weight);
    }
}
