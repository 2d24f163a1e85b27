#!/usr/bin/env bash
# Scores the offline segmenter on spliced takes (scripts/splice_takes.py): 150 labelled takes cut
# from the three shared ones, 50 per source take, in orders and lengths those do not have. Every
# argument goes to `mocapseg eval` (e.g. --after 300). Prints the mean boundary F1 at +-60 and
# +-120 frames and the mean offset of the boundaries found at +-60 (frames) over the spliced takes
# of each source take, then over all of them.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -d ../shared/data/cmu ] || { echo "splice-eval: needs the shared data at ../shared/data" >&2; exit 1; }
cli=./build/mocapseg
[ -x $cli ] || bash scripts/build.sh >/dev/null
per_take=50 seed=1
out=${TMPDIR:-/tmp}/mocapseg-splice-$per_take-$seed
if [ ! -f "$out/suite.txt" ]; then
  python3 scripts/splice_takes.py ../shared/data "$out.partial" --per-take $per_take --seed $seed
  rm -rf "$out" && mv "$out.partial" "$out"
fi
printf "%-12s %6s %7s %7s %7s\n" "spliced from" takes F1@60 F1@120 "|d|@60"
$cli eval --suite "$out/suite.txt" "$@" | awk '
  NR > 1 && $1 != "mean" {
    source = substr($1, 8, 5); f60[source] += $3; f120[source] += $4; d[source] += $9; n[source]++
    all60 += $3; all120 += $4; alld += $9; all++
  }
  END {
    for (s in n) printf "%-12s %6d %7.3f %7.3f %7.1f\n", s, n[s], f60[s] / n[s], f120[s] / n[s], d[s] / n[s]
    printf "%-12s %6d %7.3f %7.3f %7.1f\n", "all", all, all60 / all, all120 / all, alld / all
  }' | sort
