#!/bin/bash
# Session 2026-12-20 (13th), from ~05:30 UTC: the SPH blob at 1024 x 256 from t = 0 with the
# release `compare` of commit f972e1c (out/full/bin/compare-f972e1c): the integrator's state check
# before the commit and the step retries (integrator.step_retries = 10). Up to the frozen
# 9b59aa7 run's failure (t = 17.77, 3.63 tau_KH) SPH's bits are those of that run (no SPH
# result bit changed between the two commits: the KH n = 32 md5 checks of the 11th and 12th
# sessions); this run shows what the retries do at the failure. One thread, lowest priority,
# checkpoints every 10 min (THREADS=2 for two threads: the results do not depend on it). Rerun this script in a later session on the same out/ to continue:
#   setsid nohup docs/results/full-runs/queue-blob-sph-f972e1c.sh > /dev/null 2>&1 &
# 2026-12-20 07:10 UTC: this run stalled at t = 17.765 (dt 1.9e-18 after repeated retries) and
# was stopped by hand at step 4399 (docs/results/README.md); resuming it repeats the stall.
cd /work/main
CB=out/full/bin/compare-f972e1c
OUT=out/full/blob-1024-sph-f972e1c
sets="--set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true}"
if [ ! -f $OUT/sph/summary.json ] && [ ! -f $OUT/sph/error.txt ]; then
  echo "blob sph start $(date)" >> out/full/queue-sph-f972e1c.log
  nice -n 19 $CB scenes/blob.toml --out $OUT --formulations sph --threads ${THREADS:-1} --schedule sequential $sets --resume >> out/full/queue-sph-f972e1c-run.log 2>&1
  echo "blob sph rc=$? $(date)" >> out/full/queue-sph-f972e1c.log
fi
