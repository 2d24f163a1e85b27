#!/usr/bin/env bash
# Scores the offline segmenter on spliced takes (scripts/splice_takes.py): 150 labelled takes cut
# from the three shared ones, 50 per source take, in orders and lengths those do not have. Every
# argument goes to `mocapseg eval` (e.g. --after 300). Prints the mean boundary F1 at +-60 and
# +-120 frames and the mean offset of the boundaries found at +-60 (frames) over the spliced takes
# of each source take, then over all of them.
#   --stream [flags]: streams each spliced take instead (`mocapseg stream`, its events scored by
#   `mocapseg eval`) and prints, over all of them, the mean F1@60 of the streams' final
#   segmentations, the median and 90th percentile over the takes of each take's median refined
#   delay, the refined boundaries retracted before the end (superseded peaks and failed
#   revisions) and the revisions.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -d ../shared/data/cmu ] || { echo "splice-eval: needs the shared data at ../shared/data" >&2; exit 1; }
cli=./build/mocapseg
[ -x $cli ] || bash scripts/build.sh >/dev/null
stream=false
if [ "${1:-}" = --stream ]; then stream=true; shift; fi
per_take=50 seed=1
out=${TMPDIR:-/tmp}/mocapseg-splice-$per_take-$seed
if [ ! -f "$out/suite.txt" ]; then
  python3 scripts/splice_takes.py ../shared/data "$out.partial" --per-take $per_take --seed $seed
  rm -rf "$out" && mv "$out.partial" "$out"
fi
if $stream; then
  events=$(mktemp) scores=$(mktemp)
  trap 'rm -f "$events" "$scores"' EXIT
  grep -v '^#' "$out/suite.txt" | while read -r asf amc truth; do
    $cli stream "$@" --asf "$asf" --amc "$out/$amc" > "$events"
    $cli eval --truth "$out/$truth" --format json < "$events" > "$scores"
    python3 - "$events" "$scores" <<'PY'
import json, sys
events = [json.loads(line) for line in open(sys.argv[1])]
take = json.load(open(sys.argv[2]))["takes"][0]
refined = set()
retracted_after_refined = 0
last_frame = events[-1]["frames"] - 1
for e in events:
    if e["type"] == "refined":
        refined.add(e["id"])
    elif e["type"] == "retracted" and e["id"] in refined and e["emitted_at"] < last_frame:
        retracted_after_refined += 1
delay = take["delay"]["refined"]
print(take["at_60"]["f1"], delay.get("median_s", "nan"), retracted_after_refined,
      delay.get("revisions", 0))
PY
  done | python3 -c '
import math, statistics, sys
rows = [line.split() for line in sys.stdin]
medians = sorted(float(r[1]) for r in rows if r[1] != "nan")
print("takes %d  F1@60 %.3f  refined delay, median over takes %.2f s, 90th percentile %.2f s" % (
    len(rows), statistics.mean(float(r[0]) for r in rows), statistics.median(medians),
    medians[min(len(medians) - 1, math.ceil(0.9 * len(medians)) - 1)]))
print("refined then retracted before the end %d  revisions %d" % (
    sum(int(r[2]) for r in rows), sum(int(r[3]) for r in rows)))'
  exit 0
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
