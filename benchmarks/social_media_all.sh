#!/usr/bin/env bash
# The social-media-all (QWeb+SE+AR) row from scratch: the stages its runs went through, in order.
#
# Usage: bash benchmarks/social_media_all.sh [RUNS_DIR] [OUT_DIR]   (about 5.5 h on 2 cores)
#
# The committed row was trained in copies of one run folder, stopped and continued at every
# stage (results/social_media_all/README.md). A stop and a resume continue the run as the
# uninterrupted run does (trainers/dqn/trainer.py), so what matters is each stage's flags and where the
# first piece of a run ends: that fixes its exploration schedule (epsilon decays over
# --exploration-fraction of the first piece's --steps, and a resume keeps it). The stages here
# stop only where the flags or that first piece change; each writes its own results folder.
# This script chains the same commands; it has not itself been rerun end to end.
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${1:-runs/sma-repro}
OUT=${2:-results/sma_repro}
PY=${PYTHON:-.venv/bin/python}

BASE=--shallow,--augment-reward,--avoid-loops,--min-word-count,3,--n-steps,3,--value-clip,1,--centered-heads,--value-match
DECAY=--final-learning-rate,0.0001,--lr-decay-start,45000,--lr-decay-steps,12500
CTX=--learning-rate,0.0001,--exploration-initial-eps,0.2,--exploration-fraction,0.2,--eval-interval,2500
CTX=$CTX,--init-from,$RUNS/base/social-media-all/checkpoint.pt,--shallow-context,16
FINAL=--final-learning-rate,0.00001,--lr-decay-start,85000,--lr-decay-steps,7500

stage() {  # stage RUN_FOLDER OUT_FOLDER STEPS FLAGS
  "$PY" benchmarks/train_tasks.py --runs "$1" --out "$2" --tasks "social-media-all:$3:$4"
}

# 1. 0-30k at 1e-3, epsilon over the first 15k (the first piece), then on to 45k.
stage "$RUNS/base" "$OUT/base_30k" 30000 "$BASE,--exploration-fraction,0.5,--eval-interval,2500"
stage "$RUNS/base" "$OUT/base_45k" 45000 "$BASE,--exploration-fraction,0.5,--eval-interval,2500"
# 2. 45k-100k: the step size falls to 1e-4 over 12.5k, then holds (41% at 100k).
stage "$RUNS/base" "$OUT/base_100k" 100000 "$BASE,--exploration-fraction,0.5,--eval-interval,2500,$DECAY"
# 3. A new run from the 100k weights with the pooled context, 1e-4, epsilon 0.2 -> 0.05 over the
#    first piece's 5k steps (43% at +25k), then on to +85k (95-98% from +55k).
stage "$RUNS/ctx" "$OUT/ctx_25k" 25000 "$BASE,$CTX"
stage "$RUNS/ctx" "$OUT/ctx_85k" 85000 "$BASE,$CTX"
# 4. The step size falls from 1e-4 to 1e-5 over 85k-92.5k, then holds.
stage "$RUNS/ctx" "$OUT/ctx_100k" 100000 "$BASE,$CTX,$FINAL"
stage "$RUNS/ctx" "$OUT/ctx_115k" 115000 "$BASE,$CTX,$FINAL"
