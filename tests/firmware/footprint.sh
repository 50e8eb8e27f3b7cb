#!/usr/bin/env bash
# Footprint and cost of the firmware: builds it, flies it under QEMU with the fixture and with
# the same policy compacted to M = 256, 1024, 4096, reads the section sizes of each ELF and
# writes docs/firmware.md. Every firmware is built and flown twice: as shipped (its flash, RAM
# and stack figures are the ones reported and held to the targets) and with feature `sweep`,
# the worst-case sweep, test scaffolding whose figures fill the worst-case columns. Fails if a
# flight's return leaves its tolerance (host runtime 1e-3, exhaustive evaluation 1e-2), the
# fixture does not end upright, the sweep build's return is not the shipped one's, or any
# firmware's worst-case sweep fails (a trace beyond the loader's worst case, a state above the
# cost model, the largest evaluation above the documented bound, far from the data above twice
# in it).
# Fails too if a figure exceeds its stated budget (the fixture firmware's flash <= 65,536
# bytes, RAM <= 4,096); CI then checks that docs/firmware.md is what this script wrote.
# Run from anywhere: bash tests/firmware/footprint.sh
set -euo pipefail
cd "$(dirname "$0")"
logs=$(mktemp -d)
# The QEMU command line .cargo/config.toml gives `cargo run` for target $1.
runner() { sed -n "/^\[target\.$1\]/,/^\[/s/^runner = \"\(.*\)\"$/\1/p" .cargo/config.toml; }
pids=()
# The images hold source paths (panic locations of the runtime and its dependencies), so their
# size depends on where the checkout and the cargo registry are. Every build here remaps both
# to fixed names, so that the figures (and docs/firmware.md) are the same in any checkout.
# RUSTFLAGS replaces .cargo/config.toml's target rustflags, so the linker script comes too.
root=$(cd ../.. && pwd)
cargo_home=${CARGO_HOME:-$HOME/.cargo}
remap="--remap-path-prefix=$root=/lawer --remap-path-prefix=$cargo_home=/cargo"
export RUSTFLAGS="-C link-arg=-Tlink.x $remap"
# fly NAME SNAPSHOT TARGET CARGO_ARGS...: builds the firmware without the sweep ($logs/NAME.elf,
# .sections) and with it ($logs/NAME.sweep.elf, .sweep.sections) and flies each under QEMU
# (.log, .sweep.log) in the background while the next one builds: its figures are counted in
# QEMU's virtual time (-icount), whatever the host's load.
fly() {
  local name=$1 snapshot=$2 target=$3 variant
  shift 3
  local elf=target/$target/release/lawer-firmware qemu
  read -ra qemu <<<"$(runner "$target")"
  [ ${#qemu[@]} -gt 0 ] || { echo "no runner for $target in .cargo/config.toml"; exit 1; }
  for variant in "" sweep; do
    local args=(--target "$target" "$@") out=$logs/$name
    if [ -n "$variant" ]; then args+=(--features sweep) out=$out.sweep; fi
    cargo build --release -q "${args[@]}"
    cp "$elf" "$out.elf"
    readelf -S -W "$out.elf" >"$out.sections"
    # The firmware exits non-zero on any failed check; the script judges each from its output.
    "${qemu[@]}" "$out.elf" >"$out.log" 2>&1 &
    pids+=($!)
  done
  cp "$snapshot" "$logs/$name.lawer"
}
for f in budgets/pendulum-m256 pendulum budgets/pendulum-m1024 budgets/pendulum-m4096; do
  LAWER_FIXTURE=$f fly "$(basename "$f")" "../../fixtures/$f.lawer" thumbv7em-none-eabihf
done
# The signed firmware: the signed fixture, verified before use (feature `signed`).
fly signed ../../fixtures/signed/pendulum.lawer thumbv7em-none-eabihf --features signed
# A core without an FPU: the same firmware for thumbv7m-none-eabi (f32 in software) on QEMU
# mps2-an385 (Cortex-M3), with the fixture and with M = 1024.
for f in pendulum budgets/pendulum-m1024; do
  LAWER_FIXTURE=$f fly "m3-$(basename "$f")" "../../fixtures/$f.lawer" thumbv7m-none-eabi
done
# The fixed-point copies (fixtures/quantized/) on the same M3: integer arithmetic per point.
for f in pendulum budgets/pendulum-m1024; do
  LAWER_FIXTURE=$f fly "m3q-$(basename "$f")" "../../fixtures/quantized/$(basename "$f").lawer" \
    thumbv7m-none-eabi --features quantized
done
# The fixed-point fixture on a Cortex-M0 (ARMv6-M, no FPU, no 32x32->64 multiply): QEMU
# microbit (nRF51, 256 KiB flash, 16 KiB RAM).
LAWER_FIXTURE=pendulum fly m0q-pendulum ../../fixtures/quantized/pendulum.lawer thumbv6m-none-eabi \
  --features quantized
# The catch fixture (the fixture with a balancing feedback at the upright, `lawer fixtures
# --catch-only`): f32 on the M4F, its fixed-point copy (the same f32 catch) on the M3 and the M0.
LAWER_FIXTURE=pendulum-catch fly catch ../../fixtures/pendulum-catch.lawer thumbv7em-none-eabihf
LAWER_FIXTURE=pendulum-catch fly m3q-catch ../../fixtures/quantized/pendulum-catch.lawer \
  thumbv7m-none-eabi --features quantized
LAWER_FIXTURE=pendulum-catch fly m0q-catch ../../fixtures/quantized/pendulum-catch.lawer \
  thumbv6m-none-eabi --features quantized
# The same fixed-point fixture on RISC-V (rv32imac, no FPU): tests/firmware-riscv on QEMU virt.
(cd ../firmware-riscv && RUSTFLAGS="-C link-arg=-Tmemory.x -C link-arg=-Tlink.x $remap" cargo build --release -q)
rv=../firmware-riscv/target/riscv32imac-unknown-none-elf/release/lawer-firmware-riscv
readelf -S -W "$rv" >"$logs/riscv.sections"
read -ra rvq <<<"$(sed -n 's/^runner = "\(.*\)"$/\1/p' ../firmware-riscv/.cargo/config.toml)"
"${rvq[@]}" "$rv" >"$logs/riscv.log" 2>&1 &
pids+=($!)
for pid in "${pids[@]}"; do wait "$pid" || true; done
python3 - "$logs" ../../docs/firmware.md <<'PY'
import re, sys, os
logs, out = sys.argv[1:3]
def sections(path):
    sizes = {}
    for line in open(path):
        m = re.match(r"\s*\[\s*\d+\]\s+(\S+)\s+\S+\s+[0-9a-f]+\s+[0-9a-f]+\s+([0-9a-f]+)", line)
        if m:
            sizes[m.group(1)] = int(m.group(2), 16)
    return sizes
def worst(name, log):
    """The worst-case sweep's figures from a firmware log, judged again here."""
    def num(pattern):
        m = re.search(pattern, log)
        if not m:
            print(log); sys.exit(f"{name}: no match for {pattern!r}")
        return m.groups()
    wc = num(r"worst case: cells (\d+) \(near (\d+), nearest (\d+)\), points (\d+) \(near (\d+), nearest (\d+)\), exact (\w+), computed in (\d+)")
    sw = num(r"sweep of (\d+) states \((\d+\^\d+) lattice.*: in data (\d+), max instructions (\d+); far (\d+), max instructions (\d+); max cells (\d+), max points (\d+); (\d+) beyond the worst case")
    cb = num(r"cost bound \((.*)\): (\d+) \+ (\d+) cells \+ (\d+) points = (\d+) instructions at the worst case; a state's instructions at most (\d+)% of the model at its own trace; worst-case sweep (\w+)")
    w = dict(zip("cells near_cells nearest_cells points near_points nearest_points".split(), map(int, wc[:6])))
    w.update(exact=wc[6], wc_instr=int(wc[7]), states=int(sw[0]), lattice=sw[1], per_dim=sw[1].split("^")[0],
             in_n=int(sw[2]), in_max=int(sw[3]), far_n=int(sw[4]), far_max=int(sw[5]),
             max_cells=int(sw[6]), max_points=int(sw[7]), beyond=int(sw[8]), kind=cb[0], base=int(cb[1]), per_cell=int(cb[2]), per_point=int(cb[3]),
             bound=int(cb[4]), model_pct=int(cb[5]), verdict=cb[6])
    w["max"] = max(w["in_max"], w["far_max"])
    w["log"] = log.strip()
    bad = [why for why, failed in [
        ("the firmware's worst-case sweep failed", w["verdict"] != "ok"),
        ("fewer than 10,000 states swept", w["states"] < 10_000),
        ("a trace beyond the worst case", w["beyond"] > 0 or w["max_cells"] > w["cells"] or w["max_points"] > w["points"]),
        ("the bound is not the cost model at the worst case", w["bound"] != w["base"] + w["per_cell"] * w["cells"] + w["per_point"] * w["points"]),
        ("the largest evaluation exceeds the bound", w["max"] > w["bound"]),
        ("a state exceeds the cost model at its trace", w["model_pct"] > 100),
        ("far from the data above twice the in-data largest", w["far_max"] > 2 * w["in_max"]),
    ] if failed]
    if bad:
        print(log); sys.exit(f"{name}: " + "; ".join(bad))
    return w
def swept(name, shipped):
    """The sweep build's figures (feature `sweep`): its log judged by worst(), its flash, and
    its return checked to be the shipped build's."""
    log = open(f"{logs}/{name}.sweep.log").read()
    w = worst(f"{name} (--features sweep)", log)
    s = sections(f"{logs}/{name}.sweep.sections")
    w["flash"] = sum(s.get(k, 0) for k in [".vector_table", ".text", ".rodata", ".data"])
    w["instr"] = int(re.search(r"instructions per policy evaluation (\d+)", log)[1])
    ret = lambda l: (re.search(r"return (\S+) \(host", l) or [None, None])[1]
    if ret(log) is None or ret(log) != ret(shipped):
        print(shipped); print(log)
        sys.exit(f"{name}: the sweep build's return {ret(log)} is not the shipped build's {ret(shipped)}")
    return w
def figures(name):
    log = open(f"{logs}/{name}.log").read()
    s = sections(f"{logs}/{name}.sections")
    get = lambda k: s.get(k, 0)
    def num(pattern):
        m = re.search(pattern, log)
        if not m:
            print(log); sys.exit(f"{name}: no match for {pattern!r}")
        return m.group(1)
    r = dict(
        log=log.strip(), text=get(".text"), rodata=get(".rodata"),
        flash=get(".vector_table") + get(".text") + get(".rodata") + get(".data"),
        static=get(".data") + get(".bss"),
        stack=int(num(r"stack high-water (\d+)")),
        instr=int(num(r"instructions per policy evaluation (\d+)")),
        exhaustive_instr=int(num(r"exhaustive evaluation: .* instructions per evaluation (\d+)")),
        support=int(num(r"support points (\d+)")),
        ret=num(r"return (\S+) \(host"), host=num(r"\(host (\S+),"),
        host_ppb=int(num(r"relative difference (\d+) ppb")),
        exhaustive=num(r"exhaustive evaluation: return (\S+)"),
        index_ppb=int(num(r"indexed differs by (\d+) ppb")),
        upright="PASS" in log or "upright: true" in log,
        snapshot=os.path.getsize(f"{logs}/{name}.lawer"), worst=swept(name, log))
    if r["host_ppb"] > 1e6 or r["index_ppb"] > 1e7:
        print(log); sys.exit(f"{name}: return outside its tolerance")
    return r
names = ["pendulum-m256", "pendulum", "pendulum-m1024", "pendulum-m4096"]
rows = {n: figures(n) for n in names}
fx = rows["pendulum"]
if not fx["upright"]:
    print(fx["log"]); sys.exit("the fixture does not end upright")
ram = fx["static"] + fx["stack"]
sg = figures("signed")
slog = open(f"{logs}/signed.log").read()
if "PASS" not in slog or slog.count("snapshot refused") != 3:
    print(slog); sys.exit("the signed firmware did not refuse the three snapshots and fly")
verify = re.search(r"verification (\d+)\)", slog).group(1)
load_signed = re.search(r"load_signed (\d+) instructions", slog).group(1)
plain_load = re.search(r"load without signature (\d+);", slog).group(1)
main = [
    ("flash: .vector_table + .text + .rodata + .data image (snapshot included)", fx["flash"], "<= 65536"),
    ("  of which .text", fx["text"], ""),
    ("  of which .rodata (holds the snapshot)", fx["rodata"], ""),
    ("  of which the snapshot", fx["snapshot"], ""),
    ("flash of the test build with the worst-case sweep (`--features sweep`)", fx["worst"]["flash"], "none: not shipped"),
    ("static RAM: .data + .bss", fx["static"], ""),
    ("stack high-water mark (painted stack)", fx["stack"], ""),
    ("RAM in all: static + stack", ram, "<= 4096"),
    ("heap", 0, "none: no allocator is linked"),
]
# The stated budgets are checks, not table text: a figure over its target fails the script.
for what, value, target in main:
    if target.startswith("<= ") and value > int(target[3:]):
        sys.exit(f"footprint: {what.strip()} is {value}, over its budget ({target})")
text = ["# Firmware footprint and cost", "",
        "Measured by `bash tests/firmware/footprint.sh` (release build, `opt-level = 3`, LTO) on",
        f"QEMU `mps2-an386` (Cortex-M4F) with the pendulum fixture ({fx['support']} support points). The",
        "policy is validated once and then evaluated straight from the snapshot in flash: nothing",
        "of it is copied to RAM.", "",
        "Every firmware is built and flown twice: as shipped, and with feature `sweep`, the",
        "worst-case sweep (section \"Worst case\"), test scaffolding that times over 10,000",
        "evaluations. Flash, RAM and stack figures, here and in every table below, are the",
        "shipped build's; the sweep's figures are the max and bound columns. The sweep build",
        "flies the same closed loop to the same return (footprint.sh checks it).", "",
        "| figure | bytes | target |", "| --- | ---: | --- |"]
text += [f"| {n} | {v} | {t} |" for n, v, t in main]
text += ["", "## Cost against the number of support points", "",
         "The same trained policy (pendulum, seed 5, 20 collections) compacted to each M by",
         "`lawer fixtures`; instructions per evaluation of the indexed evaluation (the runtime's",
         "`Policy::evaluate`) over the closed-loop episode from the bottom, and of the exhaustive",
         "one (every support point, libm `exp`, what the format-1 runtime did) in the same",
         "firmware run. RAM is static + stack high-water mark. The return is the indexed",
         "evaluation's; the exhaustive evaluation's is beside it.", "",
         "| M | instructions per evaluation | max instructions (in data) | max instructions (far) | bound (worst case cells/points -> instructions) | flash bytes | RAM bytes | return | exhaustive: instructions | exhaustive: return |",
         "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
def bound(w):
    return f"{w['cells']}/{w['points']} -> {w['bound']}"
for n in names:
    r = rows[n]
    w = r["worst"]
    text.append(f"| {r['support']} | {r['instr']} | {w['in_max']} | {w['far_max']} | {bound(w)} | {r['flash']} | {r['static'] + r['stack']} | {r['ret']} | {r['exhaustive_instr']} | {r['exhaustive']} |")
text += ["", "Instructions are counted with SysTick under `qemu -icount shift=0` and calibrated against",
         "a loop of known length; QEMU executes one instruction per virtual-clock step, so these are",
         "instructions, not cycles (a real M4 adds wait states, pipeline refills and FPU latencies).",
         "The max columns and the bound are the worst-case sweep's (section \"Worst case\" below),",
         "from the build with `--features sweep`; the other columns are the shipped build's.", "",
         f"Closed-loop episode from the bottom with the fixture: return {fx['ret']} on the firmware, {fx['host']} from",
         f"the host runtime (`lawer run`), relative difference {fx['host_ppb']} ppb; the exhaustive evaluation",
         f"returns {fx['exhaustive']} ({fx['index_ppb']} ppb from the indexed one).", "",
         "Raw firmware output (fixture):", "", "```", fx["log"], "```", "",
         "## Signed snapshots (`--features signed`)", "",
         "The same firmware built with `--features signed` flies `fixtures/signed/pendulum.lawer`",
         "(the fixture signed with the public test key) and makes it usable only after",
         "`Policy::load_signed` verified its Ed25519 signature (ed25519-dalek, `verify_strict`)",
         "against the public key compiled in (`fixtures/signed/test-key.pub`). Before that it",
         "checks that the unsigned fixture, the fixture signed by another key and a signed copy",
         "with one payload byte changed (CRC recomputed) are refused, each with its own error.", "",
         "| figure | unsigned firmware | signed firmware | added |", "| --- | ---: | ---: | ---: |",
         f"| flash bytes | {fx['flash']} | {sg['flash']} | {sg['flash'] - fx['flash']} |",
         f"| of which .text | {fx['text']} | {sg['text']} | {sg['text'] - fx['text']} |",
         f"| RAM: static + stack high-water | {ram} | {sg['static'] + sg['stack']} | {sg['static'] + sg['stack'] - ram} |",
         f"| instructions to load (validate) the snapshot | {plain_load} | {load_signed} | {verify} |",
         f"| closed-loop return | {fx['ret']} | {sg['ret']} | |", "",
         f"Verification costs {verify} instructions once per snapshot (about {int(verify) / 168e6 * 1e3:.0f} ms at 168 MHz",
         "if one instruction took one cycle), beside the validation every load does. Its stack",
         "(the curve arithmetic) is what raises the signed firmware's RAM; the 4 KiB target is the",
         "unsigned fixture firmware's.", "",
         "Raw firmware output (signed):", "", "```", slog.strip(), "```", "",
         "## A core without an FPU (Cortex-M3, f32 in software)", "",
         "The same firmware built for `thumbv7m-none-eabi` and flown on QEMU `mps2-an385`",
         "(Cortex-M3, no FPU): every f32 operation and the kernel's exponential run in software",
         "(compiler-builtins' soft-float routines). Same snapshots, same closed loop.", "",
         "| M | core | instructions per evaluation | flash bytes | RAM bytes | return |",
         "| ---: | --- | ---: | ---: | ---: | ---: |"]
for n, m3 in [("pendulum", "m3-pendulum"), ("pendulum-m1024", "m3-pendulum-m1024")]:
    a, b = rows[n], figures(m3)
    if not b["upright"]:
        print(b["log"]); sys.exit(f"{m3}: the soft-float flight does not pass")
    text.append(f"| {a['support']} | M4F (f32 FPU) | {a['instr']} | {a['flash']} | {a['static'] + a['stack']} | {a['ret']} |")
    text.append(f"| {b['support']} | M3 (soft f32) | {b['instr']} | {b['flash']} | {b['static'] + b['stack']} | {b['ret']} |")
    text.append(f"| | M3 / M4F | {b['instr'] / a['instr']:.1f}x | | | |")
def fixed(name):
    log = open(f"{logs}/{name}.log").read()
    s = sections(f"{logs}/{name}.sections")
    get = lambda k: s.get(k, 0)
    def num(pattern):
        m = re.search(pattern, log)
        if not m:
            print(log); sys.exit(f"{name}: no match for {pattern!r}")
        return m.group(1)
    r = dict(log=log.strip(), ret=num(r"fixed-point return (\S+) \("), f32=num(r"f32 policy (\S+) \("),
             host_ppb=int(num(r"relative difference (\d+) ppb")), f32_ppb=int(num(r"differs by (\d+) ppb")),
             instr=int(num(r"instructions per policy evaluation (\d+)")),
             support=int(num(r"support points (\d+)")), stack=int(num(r"stack high-water (\d+)")),
             flash=get(".vector_table") + get(".text") + get(".rodata") + get(".data"),
             static=get(".data") + get(".bss"), snapshot=os.path.getsize(f"{logs}/{name}.lawer"),
             worst=swept(name, log))
    if "PASS" not in log or r["host_ppb"] > 1e6 or r["f32_ppb"] > 2e7:
        print(log); sys.exit(f"{name}: the fixed-point flight leaves its tolerance")
    return r
text += ["", "Soft float costs about 25 times the instructions of the FPU.", "",
         "## Fixed point on the Cortex-M3 (`--features quantized`)", "",
         "`lawer compact --quantize` writes the same policy with 16-bit codes and one scale per",
         "dimension (fixtures/quantized/, made from the two snapshots above by `lawer fixtures",
         "--quantized-only`); `QuantizedPolicy` evaluates eq. 15 with integer arithmetic per",
         "support point and solves the local regression once per evaluation in f32",
         "(docs/runtime.md, \"Fixed point\"). The firmware built with `--features quantized` flies",
         "it instead of the f32 snapshot, on the same M3, and checks its return against the host's",
         "on the same snapshot (1e-3) and the f32 policy's (2%). Flash and RAM are each firmware's",
         "own (the fixed-point one links no f32 snapshot).", "",
         "| M | core, evaluation | instructions per evaluation | flash bytes | RAM bytes | snapshot bytes | return |",
         "| ---: | --- | ---: | ---: | ---: | ---: | ---: |"]
for n, m3, q in [("pendulum", "m3-pendulum", "m3q-pendulum"), ("pendulum-m1024", "m3-pendulum-m1024", "m3q-pendulum-m1024")]:
    a, b, c = rows[n], figures(m3), fixed(q)
    ratio = b["instr"] / c["instr"]
    if ratio < 10:
        print(c["log"]); sys.exit(f"{q}: fixed point is only {ratio:.1f}x fewer instructions than soft f32")
    text.append(f"| {a['support']} | M4F, f32 (FPU) | {a['instr']} | {a['flash']} | {a['static'] + a['stack']} | {a['snapshot']} | {a['ret']} |")
    text.append(f"| {b['support']} | M3, f32 (soft float) | {b['instr']} | {b['flash']} | {b['static'] + b['stack']} | {b['snapshot']} | {b['ret']} |")
    text.append(f"| {c['support']} | M3, fixed point | {c['instr']} | {c['flash']} | {c['static'] + c['stack']} | {c['snapshot']} | {c['ret']} |")
    text.append(f"| | soft f32 / fixed point on the M3 | {ratio:.1f}x | | | | {100 * (float(c['ret']) - float(b['ret'])) / abs(float(b['ret'])):+.3f}% |")
m0, m3q = fixed("m0q-pendulum"), fixed("m3q-pendulum")
def riscv():
    log = open(f"{logs}/riscv.log").read()
    s = sections(f"{logs}/riscv.sections")
    def num(pattern):
        m = re.search(pattern, log)
        if not m:
            print(log); sys.exit(f"riscv: no match for {pattern!r}")
        return m.group(1)
    r = dict(log=log.strip(), ret=num(r"fixed-point return (\S+) \("), host_ppb=int(num(r"relative difference (\d+) ppb")),
             instr=int(num(r"per policy evaluation (\d+)")), support=int(num(r"support points (\d+)")),
             snapshot=int(num(r"snapshot (\d+) bytes")), flash=sum(s.get(k, 0) for k in [".text", ".rodata", ".data"]),
             static=s.get(".data", 0) + s.get(".bss", 0))
    if "PASS" not in log or r["host_ppb"] > 1e6:
        print(log); sys.exit("riscv: the fixed-point flight leaves its tolerance")
    return r
rv = riscv()
text += ["", "## Fixed point on a Cortex-M0 (`--target thumbv6m-none-eabi --features quantized`) and on RISC-V", "",
         "The same fixed-point firmware built for ARMv6-M and flown on QEMU `microbit` (nRF51,",
         "Cortex-M0: no FPU, no 32x32->64 multiply, which the integer kernel arithmetic then calls",
         "in software; 256 KiB flash, 16 KiB RAM), the fixture's fixed-point copy:", "",
         "| M | core | instructions per evaluation | flash bytes | RAM bytes | snapshot bytes | return |",
         "| ---: | --- | ---: | ---: | ---: | ---: | ---: |",
         f"| {m3q['support']} | M3, fixed point | {m3q['instr']} | {m3q['flash']} | {m3q['static'] + m3q['stack']} | {m3q['snapshot']} | {m3q['ret']} |",
         f"| {m0['support']} | M0, fixed point | {m0['instr']} | {m0['flash']} | {m0['static'] + m0['stack']} | {m0['snapshot']} | {m0['ret']} |",
         f"| | M0 / M3 | {m0['instr'] / m3q['instr']:.1f}x | | | | |",
         f"| {rv['support']} | RISC-V rv32imac, fixed point | {rv['instr']} | {rv['flash']} | {rv['static']} static (stack not measured) | {rv['snapshot']} | {rv['ret']} |",
         f"| | RISC-V / M3 | {rv['instr'] / m3q['instr']:.1f}x | | | | |", "",
         f"The M0 and the RISC-V core return what the host returns on the same snapshot ({m0['host_ppb']} and {rv['host_ppb']} ppb).",
         "The RISC-V firmware (`tests/firmware-riscv`, riscv-rt, QEMU `virt`, which has no flash: its",
         "image is the flash column) counts instructions with `minstret` under `-icount shift=0`; it",
         "has no worst-case sweep.", ""]
ca, cq, c0 = figures("catch"), fixed("m3q-catch"), fixed("m0q-catch")
if not ca["upright"]:
    print(ca["log"]); sys.exit("the catch fixture does not end upright")
text += ["", "## The catch on target", "",
         "`fixtures/pendulum-catch.lawer` is the fixture with a balancing catch at the upright",
         "(`lawer fixtures --catch-only`: probes of the simulated pendulum there, the laws",
         "`lawer-guard-catch` offers, and of those the one whose snapshot returns most from the fixed",
         "start). Inside its box the catch's feedback replaces eq. 15's mean; eq. 15 is still",
         "evaluated (its std and kernel weight stay), so the catch adds its own `S A` multiply-adds.",
         "The fixed-point copy (`fixtures/quantized/pendulum-catch.lawer`) carries the same catch in",
         "`f32` after the fixed-point payload (flags `FLAG_QUANTIZED | FLAG_CATCH`), and",
         "`QuantizedPolicy` applies it to the integer eq. 15's output with the same `f32` code as",
         "`Policy`. Both fly to the host's return on the same snapshot; the C firmware flies both",
         "too (tests/firmware-c/run.sh). The instructions differ from the fixture's by the catch and",
         "by the slightly different trajectory.", "",
         "| snapshot | core, evaluation | instructions per evaluation | fixture without the catch | flash bytes | RAM bytes | return | host |",
         "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
         f"| pendulum-catch | M4F, f32 (FPU) | {ca['instr']} | {fx['instr']} | {ca['flash']} | {ca['static'] + ca['stack']} | {ca['ret']} | {ca['host']} ({ca['host_ppb']} ppb) |",
         f"| quantized/pendulum-catch | M3, fixed point | {cq['instr']} | {m3q['instr']} | {cq['flash']} | {cq['static'] + cq['stack']} | {cq['ret']} | {cq['host_ppb']} ppb from the host |",
         f"| quantized/pendulum-catch | M0, fixed point | {c0['instr']} | {m0['instr']} | {c0['flash']} | {c0['static'] + c0['stack']} | {c0['ret']} | {c0['host_ppb']} ppb from the host |", ""]
text += ["", "Raw firmware output (fixed point, fixture, M3):", "", "```", m3q["log"], "```", ""]
runs = [("M4F, f32 (FPU)", rows[n]) for n in names] + [("M4F, f32 (FPU), signed", sg)]
runs += [("M3, f32 (soft float)", figures(n)) for n in ["m3-pendulum", "m3-pendulum-m1024"]]
runs += [("M3, fixed point", fixed(n)) for n in ["m3q-pendulum", "m3q-pendulum-m1024"]]
runs += [("M0, fixed point", m0)]
runs += [("M4F, f32 (FPU), catch", ca), ("M3, fixed point, catch", cq), ("M0, fixed point, catch", c0)]
kinds = {}
for _, r in runs:
    w = r["worst"]
    kinds.setdefault(w["kind"], (w["base"], w["per_cell"], w["per_point"]))
fw = fx["worst"]
text += ["## Worst case", "",
         "Built with `--features sweep` (the test build; footprint.sh builds every firmware with",
         f"it too: {fx['worst']['flash']} bytes of flash for the fixture's M4F firmware, {fx['worst']['flash'] - fx['flash']} more than shipped),",
         "after its closed-loop checks every firmware computes the loader's worst case once",
         "(`Policy::worst_case(DEFAULT_BUDGET)`, `QuantizedPolicy::worst_case`: the most cells one",
         "evaluation visits and the most support points it reads, for any finite state, near",
         "search plus nearest-data fallback; `lawer_shared::worst_case`), then evaluates every",
         f"state of a sweep ({fw['states']} states), each timed on its own with SysTick: a lattice of {fw['per_dim']} values per dim",
         f"({fw['lattice']} states) from two cells below the grid of the index to two cells above it along",
         "each dim (for the fixed-point policy the grid of its codes), plus the grid's edges and the",
         "components 1e30, -1e30, 3e38 and -3e38 as further values of each dim, every value of one",
         "dim combined with every value of the others (so the grid's corners, and each extreme with",
         "in-grid values of the other dims). In data: the",
         "evaluation found a support point within the cut-off (`!trace.nearest`); far: the",
         "nearest-data fallback answered. The firmware fails (exit status 1) if a trace exceeds the",
         "worst case's cells or points, a state's instructions exceed the cost model at its own",
         "trace, the largest exceeds the bound, or the far largest exceeds twice the in-data",
         "largest; footprint.sh checks the same figures again and fails with it.", "",
         "The bound is a linear cost model evaluated at the worst case:", "",
         "    instructions <= I0 + Ic * cells + Ip * points", "",
         "with its constants per firmware kind stated once, `COSTS` in tests/firmware/src/sweep.rs",
         "(ffi/include/lawer.h quotes the M4F one for `lawer_evaluate`):", "",
         "| firmware kind | I0 | Ic (per cell visited) | Ip (per support point read) |",
         "| --- | ---: | ---: | ---: |"]
text += [f"| {k} | {b} | {c} | {p} |" for k, (b, c, p) in kinds.items()]
text += ["", "The mean is the sweep build's own, over its closed-loop episode (the shipped build, with",
         "the evaluation inlined into the flight's loop, can differ by a few percent; its mean is in",
         "the tables above).", "",
         "| firmware | M | mean instructions (episode) | max instructions (in data) | max instructions (far) | far / in data | worst case cells (near + nearest) | worst case points (near + nearest) | bound | measured max / bound | most of the model at a state's trace |",
         "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
for kind, r in runs:
    w = r["worst"]
    text.append(f"| {kind} | {r['support']} | {w['instr']} | {w['in_max']} | {w['far_max']} | {w['far_max'] / w['in_max']:.2f} | "
                f"{w['cells']} ({w['near_cells']} + {w['nearest_cells']}) | {w['points']} ({w['near_points']} + {w['nearest_points']}) | "
                f"{w['bound']} | {100 * w['max'] / w['bound']:.0f}% | {w['model_pct']}% |")
exact = all(r["worst"]["exact"] == "true" for _, r in runs)
text += ["", f"The worst case figures are {'exact' if exact else 'NOT all exact (the budget ran out: the trivial bound)'}; computing them took the fixture's M4F firmware",
         f"{fw['wc_instr']} instructions (once per snapshot, as a loader would). No trace went beyond",
         f"them. The largest far-from-data evaluation is at most {max(r['worst']['far_max'] / r['worst']['in_max'] for _, r in runs):.2f}x the in-data one (the check allows 2x):",
         "far from the data the fallback reads the first non-empty ring's points, few, while in the",
         "data the near search reads every point of the cells within the cut-off.", "",
         "How the constants were chosen: every state's traced cells and points and its instructions",
         "were dumped from the sweep (a debug print, not kept) at M = 256, 512, 1024 and 4096 on",
         "both f32 kinds and at M = 512 and 1024 in fixed point, and the smallest linear envelope",
         "fitted (a linear programme: the least sum of the model over the states, every state at or",
         "below it), separately over the in-data states and over the far ones, where every point",
         "read is weighted and so costs the most. Envelopes (I0, Ic, Ip), in data / far: M4F f32",
         "(1238, 201, 141) / (2092, 142, 192); M3 soft float (18955, 1435, 4635) / (20996, 332,",
         "5947); M3 fixed point (13346, 160, 196) / (12124, 99, 262). The M0's constants were not",
         "fitted: they are the M3 fixed point's times 2.5 (its evaluation takes 2.2x the M3's",
         "instructions on the fixture). The fitted constants dominate both",
         "envelopes of their kind, each rounded up generously: Ip at least 1.3x the larger",
         "envelope's, Ic at least 1.2x, I0 at least 1.5x (I0 also covers the cells the near search",
         "tests without visiting them, the regression solve, the catch, and the timing's own SysTick",
         f"reads). No state now comes above {max(r['worst']['model_pct'] for _, r in runs)}% of the model at its own trace (the last column). The",
         "bound at the worst case is looser than that: the worst case adds the near search's fullest",
         "window to the fallback's longest walk, which no one state does.", "",
         "Raw output of the sweep build's worst-case lines (fixture, M4F):", "", "```"]
text += [l for l in fw["log"].splitlines() if re.search(r": (worst case|sweep of|cost bound)", l)]
text += ["```", ""]
open(out, "w").write("\n".join(text))
print("\n".join(text))
PY
rm -rf "$logs"
