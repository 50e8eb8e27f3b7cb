#!/usr/bin/env bash
# The RTIC reference integration under QEMU lm3s6965evb. First the pendulum: writes the golden
# vectors of the snapshot (default the pendulum fixture) with `lawer golden`, builds the
# application with them and runs it; it must print PASS (self-test passed, the host's return
# within 1e-6, upright at the end). Then any shape: the custom 4x2 snapshots of
# scripts/golden/custom_4x2.sh without the plant (feature `pendulum` off), f32 and fixed point
# (`fixed-point`); each must PASS with its golden vectors and FAIL with the snapshot whose
# support action was moved by 1e-3 of its range.
# Usage: bash tests/rtic-lm3s6965/run.sh [LAWER_BIN [SNAPSHOT RETURN_FILE]]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
lawer="${1:-$root/target/debug/lawer}"
[ -x "$lawer" ] || { (cd "$root" && cargo build -q -p lawer-trainer --bin lawer); lawer="$root/target/debug/lawer"; }
snapshot="${2:-$root/fixtures/pendulum.lawer}"
ret="${3:-$root/fixtures/pendulum.return.txt}"
out="$here/target/golden"
"$lawer" golden "$snapshot" --states 64 --out "$out" >/dev/null
cd "$here"
# app EXPECT SNAPSHOT GOLDEN [cargo flags]: builds and runs the application; EXPECT is PASS or FAIL.
app() {
  local expect=$1 snapshot=$2 golden=$3 log rc=0
  shift 3
  export LAWER_RTIC_SNAPSHOT="$snapshot" LAWER_RTIC_GOLDEN="$golden" LAWER_RTIC_RETURN="$ret"
  cargo clippy -q --release "$@" -- -D warnings
  log=$(timeout 120 cargo run -q --release "$@" 2>&1) || rc=$?
  echo "$log" | grep '^lawer-rtic' | sed "s|^|  [$(basename "$snapshot")${*:+ $*}] |"
  if [ "$expect" = PASS ] && { [ $rc -ne 0 ] || ! grep -q 'lawer-rtic: PASS' <<<"$log"; }; then
    echo "$log" | tail -5; echo "run.sh: the RTIC application should pass with $(basename "$snapshot")"; exit 1
  fi
  if [ "$expect" = FAIL ] && { [ $rc -eq 0 ] || ! grep -q 'FAIL' <<<"$log"; }; then
    echo "run.sh: the RTIC application should fail with $(basename "$snapshot")"; exit 1
  fi
}
app PASS "$snapshot" "$out/golden.rs"
custom="$here/target/custom"
bash "$root/scripts/golden/custom_4x2.sh" "$custom" "$lawer" >/dev/null
app PASS "$custom/f32.lawer" "$custom/golden-f32/golden.rs" --no-default-features
app FAIL "$custom/f32-moved.lawer" "$custom/golden-f32/golden.rs" --no-default-features
app PASS "$custom/fixed.lawer" "$custom/golden-fixed/golden.rs" --no-default-features --features fixed-point
app FAIL "$custom/fixed-moved.lawer" "$custom/golden-fixed/golden.rs" --no-default-features --features fixed-point
echo "run.sh: the RTIC application flies the pendulum fixture to the host's return, and self-tests the custom 4x2 snapshot (f32 and fixed point; a moved support action fails)"
