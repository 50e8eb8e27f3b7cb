/* Stack high-water marks of the C API on a Cortex-M4F (QEMU mps2-an386): paints the stack
 * below main's frame before each call and reports the deepest word the call changed (the
 * figure includes this program's small wrapper and reporting frames). Built and run by
 * run.sh beside it; docs/c-api.md "Memory" quotes its output. */
#include <stdint.h>
#include "lawer.h"
#include "key.h"
extern const uint8_t plain_start[], plain_end[], signed_start[], signed_end[], fixed_start[], fixed_end[];
extern uint32_t _ebss[];
static int semihost(int op, const void *arg) {
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
void semihost_exit(int success) { semihost(0x18, (const void *)(uintptr_t)(success ? 0x20026 : 0x20024)); }
static void print(const char *s) { semihost(0x04, s); }
static void print_int(long v) { char b[24], *p = b + 23; *p = 0; int n = v < 0; if (n) v = -v; do { *--p = (char)('0' + v % 10); v /= 10; } while (v); if (n) *--p = '-'; print(p); }
static _Alignas(16) uint8_t storage[2048];
static uint32_t *lo, *hi;
__attribute__((noinline)) static void paint(void) {
    uint32_t *sp; __asm__ volatile("mov %0, sp" : "=r"(sp));
    lo = _ebss + 16; hi = sp;
    for (uint32_t *p = lo; p < hi; p++) *p = 0xDEADBEEF;
}
/* bytes used below hi (the painted top, just under the caller's frame) */
static long used(void) { uint32_t *p = lo; while (p < hi && *p == 0xDEADBEEF) p++; return (long)((hi - p) * 4); }
__attribute__((noinline)) static int32_t do_load(const uint8_t *a, const uint8_t *b) { return lawer_load(storage, sizeof storage, a, (size_t)(b - a)); }
__attribute__((noinline)) static int32_t do_signed(void) { return lawer_load_signed(storage, sizeof storage, signed_start, (size_t)(signed_end - signed_start), KEY); }
__attribute__((noinline)) static int32_t do_eval(void) {
    int32_t rc = 0; float m, sd, w;
    for (int i = 0; i < 64; i++) { float s[2] = {-3.1f + 0.1f * (float)i, (float)(i % 11) - 5.0f}; rc |= lawer_evaluate(storage, sizeof storage, s, 2, &m, &sd, 1, &w); }
    return rc;
}
static int failed;
static void report(const char *what, int32_t rc) {
    failed |= rc != LAWER_OK; print(what); print(": rc "); print_int(rc); print(", stack "); print_int(used()); print(" bytes\n"); }
int main(void) {
    print("storage size "); print_int((long)lawer_storage_size()); print(", align "); print_int((long)lawer_storage_align()); print("\n");
    paint(); report("lawer_load (f32)", do_load(plain_start, plain_end));
    paint(); report("lawer_evaluate (f32) x64", do_eval());
    paint(); report("lawer_load (fixed point)", do_load(fixed_start, fixed_end));
    paint(); report("lawer_evaluate (fixed point) x64", do_eval());
    paint(); report("lawer_load_signed", do_signed());
    paint(); report("lawer_evaluate (signed f32) x64", do_eval());
    size_t s, a; paint(); report("lawer_shape", lawer_shape(storage, sizeof storage, &s, &a));
    if (failed) { print("lawer-stack: FAIL\n"); return 1; }
    print("lawer-stack: done\n");
    return 0;
}
