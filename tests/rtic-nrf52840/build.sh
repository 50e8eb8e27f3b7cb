#!/usr/bin/env bash
# Builds the nrf52840 reference integration for its target (thumbv7em-none-eabihf): writes the golden
# vectors of the snapshot (default the f32 pendulum fixture, fixtures/pendulum.lawer) with `lawer golden`,
# builds the application with them (clippy too) and prints its flash and RAM, which must be
# docs/boards.md's (with the default snapshot). It cannot run
# here (QEMU has no nrf52840); `cargo run --release` flashes a board through probe-rs.
# Usage: bash tests/rtic-nrf52840/build.sh [LAWER_BIN [SNAPSHOT RETURN_FILE]]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
lawer="${1:-$root/target/debug/lawer}"
[ -x "$lawer" ] || { (cd "$root" && cargo build -q -p lawer-trainer --bin lawer); lawer="$root/target/debug/lawer"; }
export LAWER_BOARD_SNAPSHOT="${2:-$root/fixtures/pendulum.lawer}"
export LAWER_BOARD_RETURN="${3:-$root/fixtures/pendulum.return.txt}"
"$lawer" golden "$LAWER_BOARD_SNAPSHOT" --states 64 --out "$here/target/golden" >/dev/null
export LAWER_BOARD_GOLDEN="$here/target/golden/golden.rs"
cd "$here"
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
[ -n "${2:-}" ] || check=(--check "$root/docs/boards.md" rtic-nrf52840)
elf="target/thumbv7em-none-eabihf/release/lawer-rtic-nrf52840"
python3 "$root/scripts/docs/elf_size.py" "$elf" "lawer-rtic-nrf52840 (f32 snapshot of $(wc -c <"$LAWER_BOARD_SNAPSHOT") bytes)" "${check[@]}"
