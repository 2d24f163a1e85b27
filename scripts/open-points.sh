#!/usr/bin/env bash
# Measures each decision on METHOD.md's open points against its alternatives, on every labelled
# shared take with the paper's detector and otherwise default parameters. Output: the tables of docs/open-points.md.
set -euo pipefail
cd "$(dirname "$0")/.."
cli=./build/mocapseg
[ -x $cli ] || bash scripts/build.sh
# The open points are the paper's: each runs its detector, with the refinement it was measured
# with (the likelihood split over whole confidence regions) unless the row sets its own,
# whatever the current defaults.
run() {
  echo "### $1"
  echo '```'
  shift
  local paper=(--method paper-whole-take --gmm-context 0)
  [[ " $* " == *" --refine "* ]] || paper+=(--refine likelihood)
  $cli eval --suite bench/takes.txt "${paper[@]}" "$@"
  echo '```'
}
run "the paper's detector, likelihood split (every row below starts from it)"
run "eq. (8) literal: C = A^T A without 1/m" --scatter-over-frames 0
run "coarse test: |z_new - zmean| > tval" --run-test deviation
run "coarse test: |zstd - zmean| > tval, as printed" --run-test literal
run "tval 12 (the paper's Seq1 value)" --tval 12
run "refinement: Table 2 halves" --refine halves
run "refinement: none (provisional frames)" --refine none
run "unpaired boundaries dropped (both feature sets must agree)" --keep-unpaired 0
run "minimum segment 1 s" --min-segment 120
run "no divergence verification" --min-divergence 0
run "no divergence verification, Table 2 halves (closest to the literal paper)" --min-divergence 0 --refine halves
