#!/usr/bin/env bash
# Issue 7, "model only what a scene requires":
#  1. a fluid-only scene with the strength, interface and body-force code compiled in
#     (default features) and out (--no-default-features), for SPH, PSPH and FSISPH;
#  2. FSISPH on one material against the same gas split into two materials (interface on).
# Runs alternate (in, out, in, out, ...) so that drifts of a shared machine hit both alike.
# Each run's RESULT line goes to $OUT, with the user-space instruction count of the whole
# process (`perf stat`, when available) added: unlike time, it does not depend on the load.
#   scripts/perf-features.sh [OUT.jsonl] [N] [STEPS] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/perf-features.jsonl}
N=${2:-128}
STEPS=${3:-10}
REPEATS=${4:-5}
BIN=target/perf-bin
scripts/perf-build.sh
: > "$OUT"
one() { # binary, then perf_step arguments
  local bin=$1; shift
  local stat; stat=$(mktemp)
  local line
  if command -v perf > /dev/null && perf stat -x, -e instructions:u -o "$stat" true 2> /dev/null; then
    line=$(perf stat -x, -e instructions:u -o "$stat" "$BIN/$bin" "$@" | sed -n 's/^RESULT //p')
    local ins; ins=$(grep instructions "$stat" | cut -d, -f1)
    # A VM without a PMU answers "<not supported>": record null.
    [[ "$ins" =~ ^[0-9]+$ ]] || ins=null
    line="${line%\}},\"instructions\":${ins}}"
  else
    line=$("$BIN/$bin" "$@" | sed -n 's/^RESULT //p')
  fi
  rm -f "$stat"
  echo "$line" >> "$OUT"
}
for r in $(seq "$REPEATS"); do
  for f in sph psph fsisph; do
    for b in full min; do
      one "perf_step-$b" formulation=$f n="$N" steps="$STEPS" threads=1 scene=fluid
    done
  done
  one perf_step-full formulation=fsisph n="$N" steps="$STEPS" threads=1 scene=two
done
echo "wrote $OUT"
