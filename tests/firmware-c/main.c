/* lawer C firmware: the pendulum fixture in flash, loaded through lawer.h (the staticlib
 * built for thumbv7em-none-eabihf) and flown for one episode from the bottom on a pendulum
 * simulated here in C (the same RK4 as lawer-shared's plant). Prints the return over
 * semihosting, and exits with success only if it matches fixtures/pendulum.return.txt (what
 * the host runtime and the Rust firmware print) within 1e-6 relative and the pendulum ends
 * upright. */
#include <math.h>
#include <stdint.h>
#include "lawer.h"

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

int main(void) {
    size_t len = (size_t)(snapshot_end - snapshot_start);
    size_t size = lawer_storage_size();
    if (size > sizeof storage || 16 % lawer_storage_align() != 0) { print("lawer-c-firmware: storage too small\n"); return 1; }
    int32_t rc = lawer_load(storage, size, snapshot_start, len);
    if (rc != LAWER_OK) { print("lawer-c-firmware: load: "); print(lawer_error_message(rc)); print("\n"); return 1; }
    size_t sdim, adim;
    if (lawer_shape(storage, size, &sdim, &adim) != LAWER_OK || sdim != 2 || adim != 1) { print("lawer-c-firmware: not a 2x1 policy\n"); return 1; }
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
