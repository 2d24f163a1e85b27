#!/usr/bin/env bash
# Checks that the shortest history the stream accepts decides as a history holding the whole
# take: for each setting (a quoted set of flags; with none given, stream-parity.sh's settings and
# others that lengthen the wait for a refinement) and each take of bench/takes.txt, reads the
# minimum from the stream's refusal of `--history 1`, runs `mocapseg stream` with that history
# and with the default one (136 s, longer than every take) and prints whether the events emitted
# while the take runs are the same (the end-of-take checks see only the frames held, by design).
# Exit status 1 when any differs.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -d ../shared/data/cmu ] || { echo "history-check: needs the shared data at ../shared/data" >&2; exit 1; }
cli=./build/mocapseg
[ -x $cli ] || bash scripts/build.sh >/dev/null
if [ $# -eq 0 ]; then
  set -- "" "--after 240" "--after 360" "--before 600 --min-segment 300" "--pending-before 0" \
    "--gmm-context 180" "--gmm-context 480" "--min-divergence 400" "--min-segment 120" \
    "--confirmation 30" "--refine-delay 0" "--min-side 60" "--min-side 600" "--min-side 900" \
    "--min-side 1500" "--method divergence" "--method divergence --gmm-context 480" \
    "--method divergence --min-segment 120" "--method divergence --min-side 900" \
    "--method paper" "--method paper --refine likelihood" "--method paper --tval 12" \
    "--method paper --normalise-window 1200" "--method paper --min-segment 120" \
    "--method paper --min-side 900" "--method paper --stable-frames 600"
fi
# The events before the end line, less those of the take's last frame (its end-of-take checks).
running_events='
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
last = lines[-1]["frames"] - 1
for e in lines[:-1]:
    if e["emitted_at"] < last: print(e["type"], e["id"], e["frame"], e["emitted_at"], *e["pending"])
'
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
status=0
while read -r asf amc _; do
  take=$(basename "$amc" .amc)
  for flags in "$@"; do
    # shellcheck disable=SC2086  # each setting is a list of flags
    minimum=$({ $cli stream --asf "bench/$asf" --amc "bench/$amc" $flags --history 1 2>&1 \
      >/dev/null || true; } | sed -n 's/.*needs at least \([0-9]*\) frames.*/\1/p')
    # shellcheck disable=SC2086
    $cli stream --asf "bench/$asf" --amc "bench/$amc" $flags --history "$minimum" > "$work/shortest"
    # shellcheck disable=SC2086
    $cli stream --asf "bench/$asf" --amc "bench/$amc" $flags > "$work/whole"
    shortest=$(python3 -c "$running_events" "$work/shortest")
    whole=$(python3 -c "$running_events" "$work/whole")
    events=$(printf '%s\n' "$whole" | grep -c . || true)
    if [ "$shortest" = "$whole" ]; then
      printf "%-6s %-42s history %5s: same %d events\n" "$take" "${flags:-(defaults)}" "$minimum" "$events"
    else
      printf "%-6s %-42s history %5s: DIFFERS\n" "$take" "${flags:-(defaults)}" "$minimum"
      diff <(printf '%s\n' "$whole") <(printf '%s\n' "$shortest") | head -4
      status=1
    fi
  done
done < <(grep -v '^#' bench/takes.txt)
exit $status
