#!/usr/bin/env bash
# The RTIC reference integration under QEMU lm3s6965evb: writes the golden vectors of the
# snapshot (default the pendulum fixture) with `lawer golden`, builds the application with
# them, runs it, and fails unless it prints PASS (self-test passed, the host's return within
# 1e-6). Usage: bash tests/rtic-lm3s6965/run.sh [LAWER_BIN [SNAPSHOT RETURN_FILE]]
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
export LAWER_RTIC_SNAPSHOT="$snapshot" LAWER_RTIC_GOLDEN="$out/golden.rs" LAWER_RTIC_RETURN="$ret"
cargo clippy -q --release -- -D warnings
log=$(timeout 120 cargo run -q --release 2>&1) || { echo "$log"; echo "run.sh: the RTIC application failed"; exit 1; }
echo "$log" | grep '^lawer-rtic'
grep -q 'lawer-rtic: PASS' <<<"$log"
