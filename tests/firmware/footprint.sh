#!/usr/bin/env bash
# Footprint and cost of the firmware: builds it, flies it under QEMU, reads the section sizes
# of the ELF and writes docs/firmware.md. Run from anywhere: bash tests/firmware/footprint.sh
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release -q
log=$(cargo run --release -q 2>&1) || { echo "$log"; echo "firmware failed under QEMU"; exit 1; }
elf=target/thumbv7em-none-eabihf/release/lawer-firmware
python3 - "$elf" "$log" ../../docs/firmware.md ../../fixtures/pendulum.lawer <<'PY'
import re, subprocess, sys, os
elf, log, out, fixture = sys.argv[1:5]
sizes = {}
for line in subprocess.run(["readelf", "-S", "-W", elf], capture_output=True, text=True, check=True).stdout.splitlines():
    m = re.match(r"\s*\[\s*\d+\]\s+(\S+)\s+\S+\s+[0-9a-f]+\s+[0-9a-f]+\s+([0-9a-f]+)", line)
    if m:
        sizes[m.group(1)] = int(m.group(2), 16)
get = lambda k: sizes.get(k, 0)
flash = get(".vector_table") + get(".text") + get(".rodata") + get(".data")
static_ram = get(".data") + get(".bss")
stack = int(re.search(r"stack high-water (\d+)", log).group(1))
instr = int(re.search(r"instructions per policy evaluation (\d+)", log).group(1))
support = int(re.search(r"support points (\d+)", log).group(1))
ret = re.search(r"return (\S+) \(host (\S+), relative difference (\d+) ppb", log)
snap = os.path.getsize(fixture)
rows = [
    ("flash: .vector_table + .text + .rodata + .data image (snapshot included)", flash, "<= 65536"),
    ("  of which .text", get(".text"), ""),
    ("  of which .rodata (holds the snapshot)", get(".rodata"), ""),
    ("  of which the snapshot", snap, ""),
    ("static RAM: .data + .bss (the policy lives in .bss)", static_ram, ""),
    ("stack high-water mark (painted stack)", stack, ""),
    ("RAM in all: static + stack", static_ram + stack, "<= 16384"),
    ("heap", 0, "none: no allocator is linked"),
]
text = ["# Firmware footprint and cost", "",
        "Measured by `bash tests/firmware/footprint.sh` (release build, `opt-level = \"s\"`, LTO) on",
        f"QEMU `mps2-an386` (Cortex-M4F) with the pendulum fixture ({support} support points).", "",
        "| figure | bytes | target |", "| --- | ---: | --- |"]
text += [f"| {n} | {v} | {t} |" for n, v, t in rows]
text += ["", f"Instructions per policy evaluation (M = {support}): **{instr}**, counted with SysTick under",
         "`qemu -icount shift=0` and calibrated against a loop of known length; QEMU executes one",
         "instruction per virtual-clock step, so these are instructions, not cycles (a real M4 adds",
         "wait states, pipeline refills and FPU latencies).", "",
         f"Closed-loop episode from the bottom: return {ret.group(1)} on the firmware, {ret.group(2)} from the host",
         f"runtime (`lawer run`), relative difference {ret.group(3)} ppb.", "",
         "Raw firmware output:", "", "```", log.strip(), "```", ""]
open(out, "w").write("\n".join(text))
print("\n".join(text))
PY
