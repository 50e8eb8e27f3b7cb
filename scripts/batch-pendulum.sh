#!/usr/bin/env bash
# Regenerates docs/batch.md: `lawer fit` on N = 10k, 40k, 100k and 1M pendulum transitions of
# one `lawer sample` file (the first N lines), with the default thinning, measured with
# /usr/bin/time -v (seconds, peak RSS); the 40k file also without thinning (--per-cell 0); and
# the thinning's own variance: seeds 1-4 of the thinning's choice at 40k and 1M.
# Run it on a quiet machine: the timings are wall-clock.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lawer-trainer
L=$PWD/target/release/lawer
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
$L sample pendulum --episodes 6667 --seed 1 --out "$dir/all.csv" >/dev/null
for n in 10000 40000 100000; do head -$((n + 1)) "$dir/all.csv" >"$dir/p$n.csv"; done
mv "$dir/all.csv" "$dir/p1000000.csv"
fit() { # NAME DATA [ARGS..]
  local name=$1 data=$2
  shift 2
  /usr/bin/time -v "$L" fit --task pendulum --data "$data" --out "$dir/$name" --json "$@" \
    >"$dir/$name.json" 2>"$dir/$name.time"
}
for n in 10000 40000 100000 1000000; do fit "n$n" "$dir/p$n.csv"; done
fit all40000 "$dir/p40000.csv" --per-cell 0
for s in 1 2 3 4; do
  fit "s40000-$s" "$dir/p40000.csv" --seed $s
  fit "s1000000-$s" "$dir/p1000000.csv" --seed $s
done
python3 - "$dir" >docs/batch.md <<'PY'
import json, re, statistics, sys
d = sys.argv[1]
def load(name):
    r = json.load(open(f"{d}/{name}.json"))
    t = open(f"{d}/{name}.time").read()
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", t).group(1)
    parts = [float(x) for x in wall.split(":")]
    r["wall"] = sum(p * 60 ** i for i, p in enumerate(reversed(parts)))
    r["rss_mb"] = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
    return r
def row(label, r):
    s = r["returns_from_starts"]
    th = r["thinning"]
    cells = f"{th['cells']:,}" if th else "-"
    print(f"| {label} | {r['transitions']:,} | {r['wall']:.1f} | {r['rss_mb']:.0f} | {cells} | "
          f"{r['transitions_kept']:,} | {r['return']:.2f} | {s['mean']:.2f} | {s['worst']:.2f} |")
print("# Batch mode at scale: a million transitions\n")
print("`bash scripts/batch-pendulum.sh` regenerates this page (about 20 minutes on 2 cores). One")
print("file of `lawer sample pendulum --episodes 6667 --seed 1` (1,000,050 transitions of random")
print("torques from random starts); N = 10k, 40k and 100k are its first N lines. Every fit is")
print("`lawer fit --task pendulum` with the paper's kernel and 150 FQI iterations, timed by")
print("`/usr/bin/time -v` (wall-clock seconds, peak resident memory) on this 2-core machine.")
print("`return` is the exploration-free return from the task's fixed start (the paper's figure,")
print("optimum about -169.5); `mean` and `worst` are over that start and the 8 other fixed starts")
print("of trainer/src/starts.rs.\n")
print("## Default thinning (4 per cell)\n")
print("| N | transitions | seconds | peak RSS MB | cells | kept | return | mean of 9 starts | worst |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for n, label in [(10000, "10k"), (40000, "40k"), (100000, "100k"), (1000000, "1M")]:
    row(label, load(f"n{n}"))
row("40k, no thinning", load("all40000"))
print("\n## The thinning's own variance\n")
print("Which transitions a crowded cell keeps is a pseudo-random choice (`--seed`, default 0).")
print("The return from the fixed start is the swing-up's timing and moves by tens from one")
print("equally good choice to the next; the mean over the 9 starts moves by a few.\n")
print("| N | seed | kept | seconds | return | mean of 9 starts | worst |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
summary = {}
for n, label in [(40000, "40k"), (1000000, "1M")]:
    runs = [load(f"n{n}")] + [load(f"s{n}-{s}") for s in range(1, 5)]
    for s, r in enumerate(runs):
        st = r["returns_from_starts"]
        print(f"| {label} | {s} | {r['transitions_kept']:,} | {r['wall']:.1f} | {r['return']:.2f} | {st['mean']:.2f} | {st['worst']:.2f} |")
    summary[label] = (statistics.median(r["return"] for r in runs),
                      statistics.median(r["returns_from_starts"]["mean"] for r in runs))
print()
for label, (ret, mean) in summary.items():
    print(f"- {label}, seeds 0-4: median return {ret:.2f}, median mean-of-9-starts {mean:.2f}")
def run(n, s):
    return load(f"n{n}") if s == 0 else load(f"s{n}-{s}")
pairs = [(run(40000, s), run(1000000, s)) for s in range(5)]
wins = [s for s, (a, b) in enumerate(pairs) if b["return"] >= a["return"]]
print(f"- the 1M fit returns at least as much as the 40k fit with the same seed on {len(wins)} of 5 "
      f"seeds ({', '.join(map(str, wins)) or 'none'})")
PY
cat >>docs/batch.md <<'MD'

## Why the cost is bounded, and what the thinning keeps

An FQI run by AWR pays, per transition, for the neighbours within the kernel's cut-off: eq.
13's hat-matrix row, eq. 14's local regression, the neighbour lists kept for all L
iterations. A log that keeps revisiting the same states makes every point's neighbourhood
denser, so time and memory grow with the square of its length (the 40k row without thinning
above). `lawer fit` therefore thins the file as it streams (trainer/src/thinning/), the
paper's local forgetting (section 4.1) applied to batch data:

- the state space is cut into cells of `--cell` (0.5) in the kernel's scaled units (half the
  kernel's unit width); an angle's circle is cut into a whole number of equal cells (69 for
  the pendulum, 0.091 rad each) with a face at the seam +-pi (trainer/src/thinning/grid.rs);
- a cell keeps at most `--per-cell` (4) transitions. A cell with no more keeps them all;
- a file that no cell of the online forgetting's own grid holds more than 4 of (the history an
  online run saves) passes whole and refits to the policy the run had;
- a crowded cell keeps a spread of actions: its transitions fall into action strata (the
  quarters of the torque range for 4 per cell) and are taken one per stratum, round by round;
  within a stratum, those with the smallest content hash, a uniform pseudo-random choice that
  depends on the values and `--seed` only, not on the order of the rows;
- the neighbours of a point are then at most 4 per cell over the cells within the cut-off, so
  the cost per kept transition is bounded and the number kept is bounded by the cells the data
  visit (7,960 for a million random-torque transitions).

Why the circle grid: the online forgetting's grid (`history::cell_of`, kept as it is because
docs/results.md measures it) floors the wrapped angle from 0, so the cell across +-pi is cut
into two fragments of 0.037 rad, each with its own cap. That is the pendulum's start state:
a thinned million-transition log, where every cell is full, held twice the density at the
bottom that it held anywhere else, and at seed 0 its policy returned -271.15 against -218.37
for 40k (the previous version of this page). With equal cells the density is even.

What it gives up: the repeated visits beyond 4 per cell. The pendulum is deterministic, so a
repeat carries no new information about the dynamics; on a noisy plant they would average the
noise, and a larger `--per-cell` (or `--per-cell 0`) buys that back at the price above.

Reading: CSV is read a line at a time and each transition goes straight into the thinning, so
a million lines never sit in memory (the peak RSS above is the FQI's). With `--bandwidth auto`
the kernel is not known while reading: the rows are held (56 bytes per pendulum transition),
thinned on a fine provisional grid (a sixteenth of each dim's standard deviation,
`bandwidth::PROVISIONAL_MULTIPLIER`) for the selection, then thinned again with the chosen
kernel. An `.npz` archive is read whole (numpy's own layout), then streamed into the
thinning.

## Columns by name, numpy archives

The CSV header decides which column is which (trainer/src/transitions_file.rs): `s0, s1, ..`,
`a0, ..`, `r` or `reward`, `next_` + each state column, `terminal` or `done`, in any order;
`--state theta,omega --action torque` names your own. A header that does not name exactly
these columns exits 2 with the columns expected and found. `.npz` files (told apart by their
first bytes) hold the arrays `observations` (N x S), `actions` (N x A), `rewards` (N),
`next_observations` (N x S) and `terminals` (N, bool or 0/1; Minari's `terminations` is taken
too), as `np.savez` or `np.savez_compressed` write them; other arrays are ignored. The reader
(trainer/src/npz/) checks the zip structure, every CRC and every `.npy` header, and takes
floats, integers and bools in either byte order and C or Fortran order. fixtures/batch holds a
600-transition CSV and the archives numpy made from it (`fixtures/batch/make_npz.py`); the
tests fit them to the same policy.
MD
