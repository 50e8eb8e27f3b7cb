#!/usr/bin/env python3
"""Prints a firmware image's flash and static RAM from its section headers (readelf -S):
flash is every allocated section that is loaded from flash (.boot2, .vector_table, .text,
.rodata, .data's initial values), static RAM .data + .bss + .uninit. The same count as
tests/firmware/footprint.sh, for the board integrations that only build.

With --check DOC NAME it also fails unless the table row of DOC that starts with
"| `NAME` |" states these three figures (docs/boards.md: figures that cannot drift).

Usage: elf_size.py ELF LABEL [--check DOC NAME]"""
import re
import subprocess
import sys

FLASH = [".boot2", ".vector_table", ".text", ".rodata", ".data"]
RAM = [".data", ".bss", ".uninit"]


def sections(path):
    out = subprocess.run(["readelf", "-S", "-W", path], check=True, capture_output=True, text=True).stdout
    sizes = {}
    for line in out.splitlines():
        m = re.match(r"\s*\[\s*\d+\]\s+(\S+)\s+\S+\s+[0-9a-f]+\s+[0-9a-f]+\s+([0-9a-f]+)", line)
        if m:
            sizes[m.group(1)] = int(m.group(2), 16)
    return sizes


def main():
    path, label = sys.argv[1:3]
    s = sections(path)
    if ".text" not in s:
        sys.exit(f"{path}: no .text section")
    flash = sum(s.get(k, 0) for k in FLASH)
    ram = sum(s.get(k, 0) for k in RAM)
    print(f"{label}: {flash} bytes of flash (.text {s['.text']}), {ram} bytes of static RAM")
    if len(sys.argv) == 6 and sys.argv[3] == "--check":
        doc, name = sys.argv[4:6]
        rows = [l for l in open(doc) if l.startswith(f"| `{name}` |")]
        figures = [f"{flash:,}", f"{s['.text']:,}", f"{ram:,}"]
        cells = [c.strip() for c in rows[0].split("|")] if rows else []
        missing = [f for f in figures if f not in cells]
        if missing:
            sys.exit(f"{doc}: the row of {name} does not state {', '.join(missing)} (measured: flash {figures[0]}, .text {figures[1]}, static RAM {figures[2]}): update it")


if __name__ == "__main__":
    main()
