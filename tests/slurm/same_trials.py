"""Compares the trial files of two `lawer experiment` result folders.

    python3 tests/slurm/same_trials.py DIR_A DIR_B

Every TASK/ALGORITHM/trial-K.json must be in both, with the same content except the
wall-clock fields (seconds, cycle_seconds, learning_seconds), which measure the machine,
not the result. Exits 1 with the first differences, else prints how many files matched.
"""
import json
import sys
from pathlib import Path

CLOCK = {"seconds", "cycle_seconds", "learning_seconds"}


def trials(root):
    return {p.relative_to(root): p for p in Path(root).glob("*/*/trial-*.json")}


def without_clock(path):
    data = json.loads(path.read_text())
    return {k: v for k, v in data.items() if k not in CLOCK}


def main(a, b):
    ta, tb = trials(a), trials(b)
    problems = [f"only in {a}: {p}" for p in sorted(set(ta) - set(tb))]
    problems += [f"only in {b}: {p}" for p in sorted(set(tb) - set(ta))]
    for rel in sorted(set(ta) & set(tb)):
        x, y = without_clock(ta[rel]), without_clock(tb[rel])
        if x != y:
            keys = sorted(k for k in set(x) | set(y) if x.get(k) != y.get(k))
            problems.append(f"{rel} differs in {', '.join(keys)}")
    if not ta:
        problems.append(f"no trial files under {a}")
    if problems:
        print("\n".join(problems[:20]), file=sys.stderr)
        return 1
    print(f"{len(ta)} trial files the same (wall-clock seconds aside)")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
