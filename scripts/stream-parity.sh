#!/usr/bin/env bash
# Checks that the stream ends with the offline segmentation: for each setting (a quoted set of
# flags; with none given, the settings the README quotes) and each take of bench/takes.txt, runs
# `mocapseg segment` and `mocapseg stream` with the same flags and prints whether the stream's
# final segments equal the offline ones, with both boundary lists when they do not.
#   --suite FILE [flags]: the same for every take of an eval suite (ASF AMC truth per line,
#   relative to FILE's folder; e.g. the spliced takes of scripts/splice-eval.sh), one setting.
# Exit status 1 when any differs.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -d ../shared/data/cmu ] || { echo "stream-parity: needs the shared data at ../shared/data" >&2; exit 1; }
cli=./build/mocapseg
[ -x $cli ] || bash scripts/build.sh >/dev/null
# Every take of an eval suite (ASF AMC truth per line, relative to the suite's folder).
suite_takes() {
  local folder; folder=$(dirname "$1")
  grep -v '^#' "$1" | while read -r asf amc _; do
    case $asf in /*) ;; *) asf=$folder/$asf ;; esac
    case $amc in /*) ;; *) amc=$folder/$amc ;; esac
    echo "$(basename "$amc" .amc) $asf $amc"
  done
}
if [ "${1:-}" = --suite ]; then
  takes=$(suite_takes "$2")
  shift 2
  set -- "$*"
else
  takes=$(suite_takes bench/takes.txt)
fi
if [ $# -eq 0 ]; then
  set -- "" "--after 240" "--after 300" "--after 360" "--before 360" "--before 450" \
    "--before 600" "--before 600 --min-segment 300" "--pending-before 0" "--gmm-context 180" \
    "--gmm-context 360" "--gmm-context 480" "--min-divergence 400" \
    "--divergence-floor 0.001 --min-divergence 1000" \
    "--method divergence" "--method divergence --after 240" "--method divergence --gmm-context 480" \
    "--method paper" "--method paper --refine likelihood" "--method paper --tval 12" \
    "--method paper --ppca-window 1200" "--method paper --normalise-window 1200"
fi
starts='import json, sys; print(" ".join(str(s["start"]) for s in json.load(sys.stdin)["segments"][1:]))'
last_line_starts='import json, sys; print(" ".join(str(s["start"]) for s in json.loads(sys.stdin.readlines()[-1])["segments"][1:]))'
status=0
while read -r take asf amc; do
  for flags in "$@"; do
    # shellcheck disable=SC2086  # each setting is a list of flags
    offline=$($cli segment --asf "$asf" --amc "$amc" $flags | python3 -c "$starts")
    # shellcheck disable=SC2086
    stream=$($cli stream --asf "$asf" --amc "$amc" $flags | python3 -c "$last_line_starts")
    if [ "$offline" = "$stream" ]; then
      printf "%-16s %-40s same (%s)\n" "$take" "${flags:-(defaults)}" "$offline"
    else
      printf "%-16s %-40s DIFFERS offline (%s) stream (%s)\n" "$take" "${flags:-(defaults)}" "$offline" "$stream"
      status=1
    fi
  done
done <<< "$takes"
exit $status
