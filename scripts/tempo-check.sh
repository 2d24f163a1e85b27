#!/usr/bin/env bash
# Does the segmenter hold when the actor moves slower or faster than CMU's? Each take of
# bench/takes.txt is segmented with --fps R: the same poses, with every duration the segmenter
# measures (its windows, minimum segment, pending regions) counted as if the take were captured
# at R, i.e. the motion performed 120/R times as slowly (R = 96: 1.25 times slower). The
# boundaries are then scored against the human labels in the file's own frames, with the
# tolerance of real time (+-60 frames: 0.5 s of the actor's time).
# usage: scripts/tempo-check.sh [segment flags...]   (e.g. --method paper)
# Prints one row per tempo: boundaries found (truth), F1@60 and F1@120 per take, and the mean.
set -euo pipefail
cd "$(dirname "$0")/.."
cli=./build/mocapseg
[ -x $cli ] || bash scripts/build.sh >/dev/null
[ -d ../shared/data/cmu ] || { echo "tempo-check: needs the shared data at ../shared/data" >&2; exit 1; }
scores=$(mktemp -d)
trap 'rm -rf "$scores"' EXIT
printf '%-28s' "tempo (--fps)"
grep -v '^#' bench/takes.txt | while read -r _ amc _; do printf ' | %-22s' "$(basename "$amc" .amc): F1@60 / @120"; done
printf ' | mean F1@60\n'
for rate in 80 96 120 150 180; do
  rm -f "$scores"/*.json
  index=0
  grep -v '^#' bench/takes.txt | while read -r asf amc truth; do
    index=$((index + 1))  # the files sort in the suite's order
    # The segmentation says fps R; scored as a 120-fps take, its frames are the file's frames.
    $cli segment "$@" --asf "bench/$asf" --amc "bench/$amc" --fps "$rate" |
      python3 -c "import json, sys; s = json.load(sys.stdin); s['fps'] = 120; print(json.dumps(s))" |
      $cli eval --truth "bench/$truth" --format json > "$(printf '%s/%03d.json' "$scores" "$index")"
  done
  python3 - "$rate" "$scores" <<'PY'
import glob, json, os, sys
rate, folder = float(sys.argv[1]), sys.argv[2]
rows = [json.load(open(path))["takes"][0] for path in sorted(glob.glob(os.path.join(folder, "*.json")))]
label = "x%.2f slower (%g)" % (120 / rate, rate) if rate < 120 else (
    "x%.2f faster (%g)" % (rate / 120, rate) if rate > 120 else "as captured (120)")
cells = ["%2d (%d)  %.3f / %.3f" % (r["at_60"]["detected"], r["at_60"]["truth"], r["at_60"]["f1"],
                                     r["at_120"]["f1"]) for r in rows]
mean = sum(r["at_60"]["f1"] for r in rows) / len(rows)
print("%-28s | %s | %.3f" % (label, " | ".join("%-22s" % c for c in cells), mean))
PY
done
