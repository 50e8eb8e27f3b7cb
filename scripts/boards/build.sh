#!/usr/bin/env bash
# Builds a board reference integration (tests/rtic-BOARD) for its target (the crate's
# .cargo/config.toml): writes the golden vectors of the snapshot (default the board's
# pendulum fixture: f32 for nrf52840, fixed point for rp2040) with `lawer golden`, builds the
# application with them (fmt and clippy too) and prints its flash and RAM, which must be
# docs/boards.md's with the default snapshot. QEMU has no such board: `cargo run --release`
# in the crate flashes one through probe-rs.
# Usage: bash scripts/boards/build.sh BOARD [LAWER_BIN [SNAPSHOT RETURN_FILE]]
set -euo pipefail
board=$1
shift
root=$(cd "$(dirname "$0")/../.." && pwd)
here="$root/tests/rtic-$board"
[ -d "$here" ] || { echo "build.sh: no board integration tests/rtic-$board"; exit 2; }
case "$board" in
  rp2040) fixture=quantized/pendulum kind=fixed-point ;;
  *) fixture=pendulum kind=f32 ;;
esac
lawer="${1:-$root/target/debug/lawer}"
[ -x "$lawer" ] || { (cd "$root" && cargo build -q -p lawer-trainer --bin lawer); lawer="$root/target/debug/lawer"; }
export LAWER_BOARD_SNAPSHOT="${2:-$root/fixtures/$fixture.lawer}"
export LAWER_BOARD_RETURN="${3:-$root/fixtures/$fixture.return.txt}"
"$lawer" golden "$LAWER_BOARD_SNAPSHOT" --states 64 --out "$here/target/golden" >/dev/null
export LAWER_BOARD_GOLDEN="$here/target/golden/golden.rs"
cd "$here"
target=$(sed -n 's/^target = "\(.*\)"/\1/p' .cargo/config.toml)
# Source paths (panic locations) would make the sizes depend on the checkout: remap them, as
# tests/firmware/footprint.sh does. RUSTFLAGS replaces .cargo/config.toml's, so the linker
# scripts come too.
cargo_home=${CARGO_HOME:-$HOME/.cargo}
export RUSTFLAGS="-C link-arg=-Tlink.x -C link-arg=-Tdefmt.x --remap-path-prefix=$root=/lawer --remap-path-prefix=$cargo_home=/cargo"
cargo fmt --check
cargo clippy -q --release -- -D warnings
cargo build -q --release
# With the default snapshot the figures are docs/boards.md's.
check=()
[ -n "${2:-}" ] || check=(--check "$root/docs/boards.md" "rtic-$board")
python3 "$root/scripts/docs/elf_size.py" "target/$target/release/lawer-rtic-$board" \
  "lawer-rtic-$board ($kind snapshot of $(wc -c <"$LAWER_BOARD_SNAPSHOT") bytes)" "${check[@]}"
