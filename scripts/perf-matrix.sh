#!/usr/bin/env bash
# Issue 7 performance summary: per-particle-step cost of SPH, PSPH and FSISPH at ~1e4, 1e5
# and 1e6 particles in 2-D and 3-D (about 50 neighbours within support in both), 1 and 2
# threads (1e6: 2 threads), plus the two-material and solid scenes for the memory by scene
# type. One JSON line per run (the perf_step example's RESULT line) goes to $OUT;
# scripts/perf-tables.py turns them into the tables of docs/performance.md.
#   scripts/perf-matrix.sh [OUT.jsonl]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/perf-matrix.jsonl}
cargo build --release -p fsisph-runner --example perf_step
BIN=target/release/examples/perf_step
: > "$OUT"
run() { "$BIN" "$@" | sed -n 's/^RESULT //p' >> "$OUT"; }
for f in sph psph fsisph; do
  for t in 1 2; do
    run formulation=$f dim=2 n=100 steps=20 threads=$t
    run formulation=$f dim=3 n=22 steps=20 threads=$t
    run formulation=$f dim=2 n=316 steps=5 threads=$t
    run formulation=$f dim=3 n=46 steps=5 threads=$t
  done
  run formulation=$f dim=2 n=1000 steps=2 threads=2
  run formulation=$f dim=3 n=100 steps=2 threads=2
done
for s in two solid; do
  run formulation=fsisph dim=2 n=316 steps=5 threads=2 scene=$s
  run formulation=fsisph dim=3 n=46 steps=5 threads=2 scene=$s
done
run formulation=sph dim=2 n=316 steps=5 threads=2 scene=two
run formulation=psph dim=2 n=316 steps=5 threads=2 scene=two
echo "wrote $OUT"
