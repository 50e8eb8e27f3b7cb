#!/usr/bin/env bash
# The C firmware: builds lawer-ffi as a staticlib for thumbv7em-none-eabihf, compiles main.c
# with arm-none-eabi-gcc against ffi/include/lawer.h, links the pendulum fixture into flash
# and flies it under QEMU mps2-an386. Exits non-zero unless the firmware prints PASS (return
# within 1e-6 relative of fixtures/pendulum.return.txt, which the Rust firmware matches to
# 0 ppb, and upright at the end). Needs gcc-arm-none-eabi and libnewlib-arm-none-eabi.
# Run from anywhere: bash tests/firmware-c/run.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
cd "$root"
cargo build --release -q -p lawer-ffi --target thumbv7em-none-eabihf
lib=target/thumbv7em-none-eabihf/release/liblawer_ffi.a
out=target/firmware-c
mkdir -p "$out"
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
  -std=c11 -O2 -Wall -Wextra -Werror -ffp-contract=off -ffunction-sections -fdata-sections \
  -nostartfiles --specs=nosys.specs -Wl,--gc-sections -T "$here/link.ld" \
  -I ffi/include -Wa,-I,fixtures \
  "$here/startup.c" "$here/main.c" "$here/snapshot.S" "$lib" -lm \
  -o "$out/lawer-c-firmware.elf"
arm-none-eabi-size "$out/lawer-c-firmware.elf"
timeout 120 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
  -serial none -semihosting-config enable=on,target=native -kernel "$out/lawer-c-firmware.elf" 2>&1 \
  | tee "$out/output.txt"
grep -q "lawer-c-firmware: PASS" "$out/output.txt"
# The Rust firmware on the same fixture: the two returns agree within 1e-6 relative.
rust=$(cd tests/firmware && cargo run --release -q 2>&1 | sed -n 's/^lawer-firmware: return \(\S*\) .*/\1/p')
c=$(sed -n 's/^lawer-c-firmware: .* return \(\S*\) .*/\1/p' "$out/output.txt")
python3 -c "import sys; r, c = float('$rust'), float('$c'); d = abs(r - c) / abs(r); print(f'C firmware {c}, Rust firmware {r}, relative difference {d:.1e}'); sys.exit(0 if d <= 1e-6 else 1)"
