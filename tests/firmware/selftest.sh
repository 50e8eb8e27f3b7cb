#!/usr/bin/env bash
# Golden self-tests on QEMU of a snapshot no built-in task made: a `lawer fit` 4x2 custom policy
# and its fixed-point copy (scripts/golden/custom_4x2.sh makes them and 256 golden states each
# with `lawer golden`); the self-test firmware (src/bin/selftest.rs) must PASS with the f32 snapshot on the Cortex-M4F
# (mps2-an386) and with the fixed-point one on the Cortex-M3 (mps2-an385), and must FAIL with
# each snapshot after one support action was moved by 1e-3 of its range (the golden vectors of
# the original). Usage: bash tests/firmware/selftest.sh [LAWER_BIN] (default: target/debug/lawer,
# built if missing).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
work=$(mktemp -d)
bash scripts/golden/custom_4x2.sh "$work" "${1:-$root/target/debug/lawer}"
# The C header of the vectors compiles as strict C99 (and C++17 where a C++ compiler is).
printf '#include "golden.h"\nint main(void) { return (int)lawer_golden_states[0] + lawer_golden_digest[0] + (int)lawer_golden_mean[0] + (int)lawer_golden_std[0] + (int)lawer_golden_kernel_weight[0] + (int)lawer_golden_tolerance[0] + (int)lawer_golden_action_range[0]; }\n' >"$work/golden.c"
for g in golden-f32 golden-fixed; do
  cc -std=c99 -pedantic -Wall -Wextra -Werror -I"$work/$g" -c "$work/golden.c" -o "$work/golden.o"
  if command -v c++ >/dev/null; then
    c++ -std=c++17 -pedantic -Wall -Werror -I"$work/$g" -x c++ -c "$work/golden.c" -o "$work/golden.o"
  fi
done
cd tests/firmware
# selftest EXPECT SNAPSHOT GOLDEN TARGET: builds and runs the self-test firmware; EXPECT is
# PASS or FAIL.
selftest() {
  local expect=$1 snapshot=$2 golden=$3 target=$4 log rc=0
  log=$(LAWER_SELFTEST_SNAPSHOT="$snapshot" LAWER_SELFTEST_GOLDEN="$golden" \
    cargo run -q --release --features selftest --bin selftest --target "$target" 2>&1) || rc=$?
  echo "$log" | grep '^lawer-selftest' | sed "s|^|  [$target $(basename "$snapshot")] |"
  if [ "$expect" = PASS ] && { [ $rc -ne 0 ] || ! grep -q 'lawer-selftest: PASS' <<<"$log"; }; then
    echo "selftest.sh: $(basename "$snapshot") on $target should pass"; echo "$log" | tail -5; exit 1
  fi
  if [ "$expect" = FAIL ] && { [ $rc -eq 0 ] || ! grep -q 'lawer-selftest: FAIL' <<<"$log"; }; then
    echo "selftest.sh: $(basename "$snapshot") on $target should fail"; exit 1
  fi
}
LAWER_SELFTEST_SNAPSHOT="$work/f32.lawer" LAWER_SELFTEST_GOLDEN="$work/golden-f32/golden.rs" \
  cargo clippy -q --release --features selftest --bin selftest -- -D warnings
selftest PASS "$work/f32.lawer" "$work/golden-f32/golden.rs" thumbv7em-none-eabihf
selftest PASS "$work/fixed.lawer" "$work/golden-fixed/golden.rs" thumbv7m-none-eabi
selftest FAIL "$work/f32-moved.lawer" "$work/golden-f32/golden.rs" thumbv7em-none-eabihf
selftest FAIL "$work/fixed-moved.lawer" "$work/golden-fixed/golden.rs" thumbv7m-none-eabi
echo "selftest.sh: the 4x2 custom snapshot passes its golden self-test on the M4F (f32) and the M3 (fixed point), and fails with a support action moved by 1e-3 of its range"
rm -rf "$work"
