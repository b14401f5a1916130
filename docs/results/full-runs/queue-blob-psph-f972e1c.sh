#!/bin/bash
# Session 2026-12-20 (13th), from ~05:30 UTC: the PSPH blob at 1024 x 256 from t = 0 with the
# release `compare` of commit f972e1c (out/full/bin/compare-f972e1c): the integrator's state check
# before the commit and the step retries (integrator.step_retries = 10). The frozen 9b59aa7
# PSPH run stopped at t = 6.607 (1.35 tau_KH, negative u on a wind particle) on 2026-12-20,
# as the 12-18 PSPH run had; PSPH's bits are the same in both binaries (KH n = 32 md5
# 24b58c1c from both), so this run repeats it up to there and shows what the retries do. One thread, lowest priority,
# checkpoints every 10 min. Rerun this script in a later session on the same out/ to continue:
#   setsid nohup docs/results/full-runs/queue-blob-psph-f972e1c.sh > /dev/null 2>&1 &
# The binary of f972e1c retries rejected steps 10 times by default (opt-in since cd579ac).
cd /work/main
CB=out/full/bin/compare-f972e1c
OUT=out/full/blob-1024-psph-f972e1c
sets="--set output.checkpoint_wall_seconds=600 --set sph.pair_cache=true --set fsisph.options={pair_cache=true}"
if [ ! -f $OUT/psph/summary.json ] && [ ! -f $OUT/psph/error.txt ]; then
  echo "blob psph start $(date)" >> out/full/queue-psph-f972e1c.log
  nice -n 19 $CB scenes/blob.toml --out $OUT --formulations psph --threads 1 --schedule sequential $sets --resume >> out/full/queue-psph-f972e1c-run.log 2>&1
  echo "blob psph rc=$? $(date)" >> out/full/queue-psph-f972e1c.log
fi
