#!/usr/bin/env bash
# Stack high-water marks of lawer_load, lawer_load_signed, lawer_evaluate and lawer_shape on
# the Cortex-M4F (QEMU mps2-an386), with the staticlib tests/firmware-c/run.sh builds and its
# start-up code and linker script. Needs gcc-arm-none-eabi, libnewlib-arm-none-eabi and
# qemu-system-arm. Run from anywhere: bash ffi/tests/stack/run.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
cd "$root"
cargo build --release -q -p lawer-ffi --target thumbv7em-none-eabihf
out=target/ffi-stack
mkdir -p "$out"
python3 -c "
k = open('fixtures/signed/test-key.pub').read().strip()
print('static const unsigned char KEY[32] = {' + ','.join('0x' + k[i:i + 2] for i in range(0, 64, 2)) + '};')" > "$out/key.h"
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
  -std=c11 -O2 -Wall -Wextra -Werror -ffunction-sections -fdata-sections \
  -nostartfiles --specs=nosys.specs -Wl,--gc-sections -T tests/firmware-c/link.ld \
  -I ffi/include -I "$out" -Wa,-I,fixtures \
  tests/firmware-c/startup.c "$here/main.c" "$here/snap.S" \
  target/thumbv7em-none-eabihf/release/liblawer_ffi.a -lm -o "$out/lawer-stack.elf"
timeout 120 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
  -serial none -semihosting-config enable=on,target=native -kernel "$out/lawer-stack.elf" 2>&1 \
  | tee "$out/output.txt"
grep -q "lawer-stack: done" "$out/output.txt"
