#!/bin/bash
# Session 2026-12-21 (18th), from 23:12 UTC: the two paper runs still missing, with the release
# `compare` of commit b7b224f (out/full/bin/compare-b7b224f; chunks sized by the particle
# count, so another trajectory at round-off than the older binaries):
#   lane A: the blob 1024 x 256 for PSPH from t = 0, with the step retries the 2026-12-20 PSPH
#           rerun showed it needs (integrator.step_retries = 10; the PSPH run without them
#           stopped at t = 6.607 twice);
#   lane B: the shock-water column at 50 rings per radius for FSISPH from t = 0.
# Lane A stalled (2026-12-22 01:29 UTC): at t = 7.685 (1.57 tau_KH, step ~2100) the retries cut
# dt from 3.97e-3 to 2.7e-17 within ~50 steps without getting past the rejected state; it was
# stopped by hand and is not resumed any more (docs/results/README.md, eighteenth session).
# One thread each, lowest priority, checkpoints every 10 minutes. Rerun this script in a later
# session on the same out/ to continue (each run resumes from its checkpoint):
#   setsid nohup docs/results/full-runs/queue-b7b224f.sh > /dev/null 2>&1 &
cd /work/main
CB=out/full/bin/compare-b7b224f
sets="--set output.checkpoint_wall_seconds=600 --threads 1 --schedule sequential --resume"
lane_a() {
  OUT=out/full/blob-1024-psph-b7b224f
  pgrep -f -- "--out $OUT" > /dev/null && return
  if [ ! -f $OUT/psph/summary.json ] && [ ! -f $OUT/psph/error.txt ]; then
    echo "blob psph start $(date)" >> out/full/queue-b7b224f.log
    nice -n 19 $CB scenes/blob.toml --out $OUT --formulations psph --set integrator.step_retries=10 $sets >> out/full/blob-psph-b7b224f-run.log 2>&1
    echo "blob psph rc=$? $(date)" >> out/full/queue-b7b224f.log
  fi
}
lane_b() {
  OUT=out/full/water-column-50-b7b224f
  pgrep -f -- "--out $OUT" > /dev/null && return
  if [ ! -f $OUT/fsisph/summary.json ] && [ ! -f $OUT/fsisph/error.txt ]; then
    echo "water column fsisph start $(date)" >> out/full/queue-b7b224f.log
    nice -n 19 $CB scenes/shock-water-column.toml --out $OUT --formulations fsisph $sets >> out/full/wc-fsisph-b7b224f-run.log 2>&1
    echo "water column fsisph rc=$? $(date)" >> out/full/queue-b7b224f.log
  fi
}
lane_b &
wait
