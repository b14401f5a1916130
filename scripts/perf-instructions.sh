#!/usr/bin/env bash
# Load-independent half of the "model only what a scene requires" benchmark: instructions
# executed per particle-step (valgrind callgrind's Ir, exact and repeatable, unlike time on a
# shared machine), for a fluid scene with the optional physics compiled in and out, and for
# FSISPH on one material against two. Steps are isolated by difference: Ir(1 + S steps) −
# Ir(1 step) = S steps, so initialisation and start-up cancel.
#   scripts/perf-instructions.sh [N] [S]     (needs valgrind; prints a Markdown table)
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-48}
S=${2:-4}
# valgrind cannot run AVX-512 instructions, which the host-CPU build of .cargo/config.toml
# may contain: these binaries are built for generic x86-64 in their own target directory
# (the same results bit for bit; docs/performance.md, "Code generation for the host CPU").
export RUSTFLAGS="-C target-cpu=x86-64" CARGO_TARGET_DIR=target/generic
BIN=target/generic/perf-bin
PERF_BIN=$BIN scripts/perf-build.sh
ir() { # binary, then perf_step arguments: instructions of the whole process
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$BIN/$1" "${@:2}" 2>&1 \
    | sed -n 's/^==[0-9]*== Collected : //p'
}
per_step() { # binary, formulation, scene
  local a b
  a=$(ir "$1" formulation="$2" scene="$3" n="$N" steps=1 threads=1)
  b=$(ir "$1" formulation="$2" scene="$3" n="$N" steps=$((1 + S)) threads=1)
  python3 -c "print(f'{($b - $a) / ($S * $N * $N):.1f}')"
}
echo "| formulation | scene | build | instructions per particle-step |"
echo "|---|---|---|---|"
for f in sph psph fsisph; do
  for b in full min; do
    echo "| $f | fluid | $b | $(per_step perf_step-$b $f fluid) |"
  done
done
echo "| fsisph | two | full | $(per_step perf_step-full fsisph two) |"
