#!/usr/bin/env bash
# Does the segmenter cut a take at the same times at another capture rate? Each take of
# bench/takes.txt is resampled to 120/N fps (scripts/resample_amc.py, every Nth frame) and
# segmented with --fps 120/N; prints both boundary lists in 120-fps frames and the largest gap.
# usage: scripts/rate-check.sh [N (default 2)] [segment flags...]
set -euo pipefail
cd "$(dirname "$0")/.."
every=${1:-2}; shift || true
cli=./build/mocapseg
[ -x $cli ] || bash scripts/build.sh >/dev/null
out=${TMPDIR:-/tmp}/mocapseg-rate-check; mkdir -p "$out"
fps=$(python3 -c "print(120 / $every)")
boundaries() { $cli segment "$@" | python3 -c "import json, sys; print(' '.join(str(b) for b in json.load(sys.stdin)['boundaries']))"; }
grep -v '^#' bench/takes.txt | while read -r asf amc _; do
  asf=bench/$asf amc=bench/$amc take=$(basename "$amc" .amc)
  python3 scripts/resample_amc.py "$amc" "$out/$take.amc" --every "$every"
  full=$(boundaries --asf "$asf" --amc "$amc" "$@")
  resampled=$(boundaries --asf "$asf" --amc "$out/$take.amc" --fps "$fps" "$@")
  python3 - "$take" "$every" "$fps" "$full" "$resampled" <<'PY'
import sys
take, every, fps, full, low = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4].split(), sys.argv[5].split()
full, low = [int(b) for b in full], [every * int(b) for b in low]
gap = max((abs(a - b) for a, b in zip(full, low)), default=0) if len(full) == len(low) else None
print("%s  120 fps: %s\n%s  %s fps: %s  (x%d)  largest gap: %s" % (
    take, full, " " * len(take), fps, low, every, "%d frames" % gap if gap is not None else "counts differ"))
PY
done
