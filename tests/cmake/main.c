/* Loads a snapshot (argv[1]) through lawer::lawer, prints its identity and one evaluation;
 * exits 0 only if both succeed. */
#include <stdio.h>
#include <stdlib.h>
#include "lawer.h"

static lawer_storage_t storage;

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: lawer_cmake_example SNAPSHOT\n"); return 2; }
    FILE *f = fopen(argv[1], "rb");
    if (!f) { perror(argv[1]); return 2; }
    static uint8_t bytes[1 << 20];
    size_t len = fread(bytes, 1, sizeof bytes, f);
    fclose(f);
    int32_t rc = lawer_load(&storage, sizeof storage, bytes, len);
    if (rc != LAWER_OK) { fprintf(stderr, "load: %s\n", lawer_error_message(rc)); return 1; }
    lawer_info_t info;
    size_t s, a;
    if (lawer_info(&storage, sizeof storage, &info) != LAWER_OK ||
        lawer_shape(&storage, sizeof storage, &s, &a) != LAWER_OK) return 1;
    float state[6] = {0}, mean[3], w;
    rc = lawer_evaluate(&storage, sizeof storage, state, s, mean, NULL, a, &w);
    if (rc != LAWER_OK) { fprintf(stderr, "evaluate: %s\n", lawer_error_message(rc)); return 1; }
    printf("lawer %s: %zux%zu snapshot, format %u, M = %u, mean action at 0: %g\n", lawer_version(), s, a,
           (unsigned)info.format, (unsigned)info.support_points, (double)mean[0]);
    return 0;
}
