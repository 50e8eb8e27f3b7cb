#!/usr/bin/env bash
# The C firmware: builds lawer-ffi as a staticlib for thumbv7em-none-eabihf, compiles main.c
# with arm-none-eabi-gcc against ffi/include/lawer.h, links the pendulum fixture into flash
# and flies it under QEMU mps2-an386. Exits non-zero unless the firmware prints PASS (return
# within 1e-6 relative of fixtures/pendulum.return.txt, which the Rust firmware matches to
# 0 ppb, and upright at the end). Needs gcc-arm-none-eabi and libnewlib-arm-none-eabi.
#
# Three firmwares (main.c's build variants):
#   full     every library feature; the golden self-test of the fixture (`lawer golden`'s
#            golden.h) and LAWER_STORAGE_SIZE/ALIGN equal to the functions;
#   minimal  the library built for production of this firmware, `--no-default-features
#            --features s2a1,f32` (one shape, f32, no verifier), nothing but the flight: its
#            flash (text + data, the snapshot included) must be at most 80,000 bytes;
#   checks   the minimal library with the self-test, and a fixed-point snapshot and a signed
#            load refused with LAWER_E_UNSUPPORTED_KIND and LAWER_E_NO_VERIFIER;
#   catch, catch-fixed   the full library flying the catch fixture (fixtures/pendulum-catch.lawer,
#            a balancing feedback at the upright) and its fixed-point copy, each self-tested
#            against its own golden vectors first; the f32 one's return must be the Rust
#            firmware's on the same snapshot within 1e-6.
# Prints each one's size; writes target/firmware-c/sizes.txt. Run from anywhere:
# bash tests/firmware-c/run.sh [LAWER_BIN]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
cd "$root"
out=target/firmware-c
mkdir -p "$out"
lawer="${1:-$root/target/debug/lawer}"
[ -x "$lawer" ] || { cargo build -q -p lawer-trainer --bin lawer; lawer="$root/target/debug/lawer"; }
"$lawer" golden fixtures/pendulum.lawer --states 256 --out "$out/golden" >/dev/null
# The most flash the minimal firmware may link (issue 40: a 2x1 f32 unsigned policy).
max_flash=80000
lib=target/thumbv7em-none-eabihf/release/liblawer_ffi.a
# firmware NAME CFLAGS... : compiles and links main.c against $lib as $out/NAME.elf.
firmware() {
  local name=$1
  shift
  arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
    -std=c11 -O2 -Wall -Wextra -Werror -ffp-contract=off -ffunction-sections -fdata-sections \
    -nostartfiles --specs=nosys.specs -Wl,--gc-sections -Wl,--no-warn-execstack -T "$here/link.ld" \
    -I ffi/include -I "${golden:-$out/golden}" -Wa,-I,fixtures "$@" \
    "$here/startup.c" "$here/main.c" "$here/snapshot.S" "$out/$name.a" -lm \
    -o "$out/$name.elf"
}
# fly NAME: runs $out/NAME.elf under QEMU; fails unless it prints PASS.
fly() {
  timeout 120 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
    -serial none -semihosting-config enable=on,target=native -kernel "$out/$1.elf" 2>&1 \
    | tee "$out/$1.txt" | sed "s/^/  [$1] /"
  grep -q "lawer-c-firmware: PASS" "$out/$1.txt" || { echo "run.sh: the $1 C firmware failed"; exit 1; }
}
cargo build --release -q -p lawer-ffi --target thumbv7em-none-eabihf
cp "$lib" "$out/full.a"
cargo build --release -q -p lawer-ffi --target thumbv7em-none-eabihf --no-default-features --features s2a1,f32
cp "$lib" "$out/minimal.a"
cp "$out/minimal.a" "$out/checks.a"
firmware full -DLAWER_GOLDEN -DLAWER_FULL_BUILD
firmware minimal
firmware checks -DLAWER_GOLDEN -DLAWER_MINIMAL_CHECKS "$here/fixed_point.S"
: >"$out/sizes.txt"
for name in full minimal checks; do
  read -r text data bss _ <<<"$(arm-none-eabi-size "$out/$name.elf" | tail -1)"
  echo "$name text $text data $data bss $bss flash $((text + data))" | tee -a "$out/sizes.txt"
  fly "$name"
done
read -r _ _ _ _ _ _ _ _ minimal_flash <<<"$(grep '^minimal' "$out/sizes.txt")"
snapshot=$(stat -c %s fixtures/pendulum.lawer)
echo "minimal C firmware: $minimal_flash bytes of flash (the snapshot's $snapshot included), at most $max_flash"
[ "$minimal_flash" -le "$max_flash" ] || { echo "run.sh: the minimal firmware's flash exceeds $max_flash bytes"; exit 1; }
# The Rust firmware on the same fixture: the two returns agree within 1e-6 relative.
rust=$(cd tests/firmware && cargo run --release -q 2>&1 | sed -n 's/^lawer-firmware: return \(\S*\) .*/\1/p')
c=$(sed -n 's/^lawer-c-firmware: .* return \(\S*\) .*/\1/p' "$out/full.txt")
python3 -c "import sys; r, c = float('$rust'), float('$c'); d = abs(r - c) / abs(r); print(f'C firmware {c}, Rust firmware {r}, relative difference {d:.1e}'); sys.exit(0 if d <= 1e-6 else 1)"
# The catch on target: the catch fixture and its fixed-point copy through the full library.
for variant in catch:pendulum-catch catch-fixed:quantized/pendulum-catch; do
  name=${variant%%:*} snap=${variant#*:}
  "$lawer" golden "fixtures/$snap.lawer" --states 256 --out "$out/golden-$name" >/dev/null
  cp "$out/full.a" "$out/$name.a"
  golden="$out/golden-$name" firmware "$name" -DLAWER_GOLDEN -DLAWER_FULL_BUILD \
    "-DLAWER_SNAPSHOT_FILE=\"$snap.lawer\"" "-DLAWER_RETURN_FILE=\"$snap.return.txt\""
  fly "$name"
done
rust=$(cd tests/firmware && LAWER_FIXTURE=pendulum-catch cargo run --release -q 2>&1 | sed -n 's/^lawer-firmware: return \(\S*\) .*/\1/p')
c=$(sed -n 's/^lawer-c-firmware: .* return \(\S*\) .*/\1/p' "$out/catch.txt")
python3 -c "import sys; r, c = float('$rust'), float('$c'); d = abs(r - c) / abs(r); print(f'catch: C firmware {c}, Rust firmware {r}, relative difference {d:.1e}'); sys.exit(0 if d <= 1e-6 else 1)"
