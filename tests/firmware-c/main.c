/* lawer C firmware: the pendulum fixture in flash, loaded through lawer.h (the staticlib
 * built for thumbv7em-none-eabihf) and flown for one episode from the bottom on a pendulum
 * simulated here in C (the same RK4 as lawer-shared's plant). Prints the return over
 * semihosting, and exits with success only if it matches fixtures/pendulum.return.txt (what
 * the host runtime and the Rust firmware print) within 1e-6 relative and the pendulum ends
 * upright.
 *
 * Built three ways by run.sh:
 *   -DLAWER_GOLDEN: also runs the golden self-test (lawer_selftest) of golden.h, which `lawer
 *     golden` wrote for the fixture, and prints lawer_info() and lawer_version();
 *   -DLAWER_FULL_BUILD: the library has every feature: lawer_storage_size() and
 *     lawer_storage_align() must equal LAWER_STORAGE_SIZE and LAWER_STORAGE_ALIGN (otherwise
 *     at most);
 *   -DLAWER_MINIMAL_CHECKS: the library is built with shape s2a1 and f32 only: a fixed-point
 *     snapshot must be refused with LAWER_E_UNSUPPORTED_KIND and lawer_load_signed() with
 *     LAWER_E_NO_VERIFIER. */
#include <math.h>
#include <stdint.h>
#include "lawer.h"
#ifdef LAWER_GOLDEN
#include "golden.h"
#endif

extern const uint8_t snapshot_start[], snapshot_end[];
extern const char expected_return[];

static int semihost(int op, const void *arg) {
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_exit(int success) {
    /* SYS_EXIT: ADP_Stopped_ApplicationExit is exit status 0, anything else 1. */
    semihost(0x18, (const void *)(uintptr_t)(success ? 0x20026 : 0x20024));
}

static void print(const char *s) { semihost(0x04, s); }

/* "x" with 6 decimals, integer arithmetic only. */
static void print_fixed(double x) {
    char buf[40], *p = buf + sizeof buf - 1;
    *p = 0;
    int neg = x < 0;
    uint64_t v = (uint64_t)((neg ? -x : x) * 1e6 + 0.5);
    for (int i = 0; i < 6; i++) { *--p = (char)('0' + v % 10); v /= 10; }
    *--p = '.';
    do { *--p = (char)('0' + v % 10); v /= 10; } while (v);
    if (neg) *--p = '-';
    print(p);
}

static void print_int(long x) {
    char buf[24], *p = buf + sizeof buf - 1;
    *p = 0;
    int neg = x < 0;
    unsigned long v = (unsigned long)(neg ? -x : x);
    do { *--p = (char)('0' + v % 10); v /= 10; } while (v);
    if (neg) *--p = '-';
    print(p);
}

static double parse_return(const char *s) {
    int neg = *s == '-';
    if (neg) s++;
    double x = 0.0, scale = 0.1;
    while (*s >= '0' && *s <= '9') x = x * 10.0 + (*s++ - '0');
    if (*s == '.') s++;
    while (*s >= '0' && *s <= '9') { x += scale * (*s++ - '0'); scale *= 0.1; }
    return neg ? -x : x;
}

/* The pendulum of docs/design.md: theta'' = (m g sin(theta) + u) / (m l^2 / 2), RK4, dt 0.05. */
#define PI 3.14159265358979323846
static const double MASS = 1.0, LENGTH = 1.0, GRAVITY = 9.81, DT = 0.05, MAX_TORQUE = 5.0;

static double wrap(double x) {
    double two_pi = 2.0 * PI, y = fmod(x + PI, two_pi);
    if (y < 0.0) y += two_pi;
    double w = y - PI;
    return w >= PI ? w - two_pi : w;
}

static void derivative(const double x[2], double u, double out[2]) {
    out[0] = x[1];
    out[1] = (MASS * GRAVITY * sin(x[0]) + u) / (0.5 * MASS * LENGTH * LENGTH);
}

static void rk4(const double x[2], double u, double h, double out[2]) {
    double k1[2], k2[2], k3[2], k4[2], t[2];
    derivative(x, u, k1);
    for (int i = 0; i < 2; i++) t[i] = x[i] + h / 2.0 * k1[i];
    derivative(t, u, k2);
    for (int i = 0; i < 2; i++) t[i] = x[i] + h / 2.0 * k2[i];
    derivative(t, u, k3);
    for (int i = 0; i < 2; i++) t[i] = x[i] + h * k3[i];
    derivative(t, u, k4);
    for (int i = 0; i < 2; i++) out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static _Alignas(16) uint8_t storage[2048];
static lawer_storage_t second;

#ifdef LAWER_MINIMAL_CHECKS
extern const uint8_t fixed_point_start[], fixed_point_end[];
#endif

/* The checks of the build variants (see the top); 0 if they pass. */
static int variant_checks(size_t size) {
    size_t align = lawer_storage_align();
#ifdef LAWER_FULL_BUILD
    if (size != LAWER_STORAGE_SIZE || align != LAWER_STORAGE_ALIGN) { print("lawer-c-firmware: LAWER_STORAGE_SIZE/ALIGN differ from the functions\n"); return 1; }
#else
    if (size > LAWER_STORAGE_SIZE || align > LAWER_STORAGE_ALIGN) { print("lawer-c-firmware: storage larger than LAWER_STORAGE_SIZE/ALIGN\n"); return 1; }
#endif
    if (sizeof second < size) { print("lawer-c-firmware: lawer_storage_t too small\n"); return 1; }
#ifdef LAWER_MINIMAL_CHECKS
    static const uint8_t key[32] = {0};
    int32_t rc = lawer_load(&second, sizeof second, fixed_point_start, (size_t)(fixed_point_end - fixed_point_start));
    if (rc != LAWER_E_UNSUPPORTED_KIND) { print("lawer-c-firmware: fixed point not refused: "); print(lawer_error_message(rc)); print("\n"); return 1; }
    rc = lawer_load_signed(&second, sizeof second, snapshot_start, (size_t)(snapshot_end - snapshot_start), key);
    if (rc != LAWER_E_NO_VERIFIER) { print("lawer-c-firmware: signed load not refused: "); print(lawer_error_message(rc)); print("\n"); return 1; }
    print("lawer-c-firmware: minimal library: fixed point and signed loads refused with their codes\n");
#endif
#ifdef LAWER_GOLDEN
    lawer_info_t info;
    if (lawer_info(storage, size, &info) != LAWER_OK) { print("lawer-c-firmware: info failed\n"); return 1; }
    print("lawer-c-firmware: lawer ");
    print(lawer_version());
    print(", snapshot format ");
    print_int((long)info.format);
    print(", M = ");
    print_int((long)info.support_points);
    print("\n");
    const lawer_golden_t golden = LAWER_GOLDEN_INIT;
    size_t failed = 0;
    int32_t st = lawer_selftest(storage, size, &golden, &failed);
    if (st != LAWER_OK) { print("lawer-c-firmware: self-test FAIL at state "); print_int((long)failed); print(": "); print(lawer_error_message(st)); print("\n"); return 1; }
    print("lawer-c-firmware: self-test of ");
    print_int(LAWER_GOLDEN_COUNT);
    print(" golden states passed\n");
#endif
    return 0;
}

int main(void) {
    size_t len = (size_t)(snapshot_end - snapshot_start);
    size_t size = lawer_storage_size();
    if (size > sizeof storage || 16 % lawer_storage_align() != 0) { print("lawer-c-firmware: storage too small\n"); return 1; }
    int32_t rc = lawer_load(storage, size, snapshot_start, len);
    if (rc != LAWER_OK) { print("lawer-c-firmware: load: "); print(lawer_error_message(rc)); print("\n"); return 1; }
    size_t sdim, adim;
    if (lawer_shape(storage, size, &sdim, &adim) != LAWER_OK || sdim != 2 || adim != 1) { print("lawer-c-firmware: not a 2x1 policy\n"); return 1; }
    if (variant_checks(size) != 0) return 1;
    double x[2] = {wrap(PI), 0.0}, total = 0.0;
    int upright = 0;
    for (int step = 0; step < 150; step++) {
        float s[2] = {(float)x[0], (float)x[1]}, mean, weight;
        rc = lawer_evaluate(storage, size, s, 2, &mean, 0, 1, &weight);
        if (rc != LAWER_OK) { print("lawer-c-firmware: evaluate: "); print(lawer_error_message(rc)); print("\n"); return 1; }
        double u = (double)mean;
        u = u < -MAX_TORQUE ? -MAX_TORQUE : (u > MAX_TORQUE ? MAX_TORQUE : u);
        total += -1.0 * x[0] * x[0] - 0.005 * u * u;
        double next[2];
        rk4(x, u, DT, next);
        x[0] = wrap(next[0]);
        x[1] = next[1];
        upright = fabs(x[0]) < 0.1 ? upright + 1 : 0;
    }
    double expected = parse_return(expected_return);
    double rel = fabs(total - expected) / fabs(expected);
    print("lawer-c-firmware: storage ");
    print_int((long)size);
    print(" bytes, return ");
    print_fixed(total);
    print(" (expected ");
    print_fixed(expected);
    print(", relative difference ");
    print_int((long)(rel * 1e9 + 0.5));
    print(" ppb), upright for the last ");
    print_int(upright);
    print(" steps\n");
    if (rel <= 1e-6 && upright >= 25) { print("lawer-c-firmware: PASS\n"); return 0; }
    print("lawer-c-firmware: FAIL\n");
    return 1;
}
