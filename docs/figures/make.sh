#!/usr/bin/env bash
# Regenerates the figures README.md shows, from a bundled scenario:
#   docs/figures/readme_summary.png    the run report's summary figure
#   docs/figures/readme_filmstrip.png  a still of the learned motion (the report's filmstrip)
# One short optimization of RB1 (assets/scenarios/rb1.yaml) with the
# calibrated (1+1)-CMA-ES, then `safeprio report` on its run directory; the
# two figures are copied out of the report. Deterministic apart from the wall
# time printed in the summary.
#
#   docs/figures/make.sh [--safeprio BIN] [--budget N] [--out DIR]
#
# Defaults: BIN = build/bin/safeprio, N = 200 rollouts (the README's figures),
# DIR = docs/figures. ctest runs it with --budget 3 into a scratch directory
# (test readme_figures). Exit 0 on success, 1 when a step fails or a figure is
# missing or larger than the limit below, 2 on bad usage.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
safeprio="$root/build/bin/safeprio"
budget=200
out="$root/docs/figures"
most_bytes=$((300 * 1024))   # each committed figure stays below 300 KiB

usage() { echo "usage: $0 [--safeprio BIN] [--budget N] [--out DIR]" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --safeprio) [ $# -ge 2 ] || usage; safeprio="$2"; shift 2 ;;
    --budget) [ $# -ge 2 ] || usage; budget="$2"; shift 2 ;;
    --out) [ $# -ge 2 ] || usage; out="$2"; shift 2 ;;
    *) usage ;;
  esac
done
case "$budget" in ''|*[!0-9]*) echo "$0: --budget must be a positive integer, got '$budget'" >&2; exit 2 ;; esac
[ -x "$safeprio" ] || { echo "$0: $safeprio is not an executable (build it, or pass --safeprio)" >&2; exit 2; }

work="$(mktemp -d "${TMPDIR:-/tmp}/safeprio-readme-figures.XXXXXX")"
trap 'rm -rf "$work"' EXIT

"$safeprio" optimize "$root/assets/scenarios/rb1.yaml" --algo cmaes11-calibrated --budget "$budget" --reps 1 \
  --seed 1 --threads 1 --quiet --no-report --out "$work/run"
"$safeprio" report "$work/run"

mkdir -p "$out"
status=0
for pair in summary.png:readme_summary.png filmstrip.png:readme_filmstrip.png; do
  from="$work/run/${pair%%:*}" to="$out/${pair##*:}"
  if [ ! -s "$from" ]; then
    echo "$0: the report did not write ${pair%%:*}" >&2; status=1; continue
  fi
  if [ "$(head -c 8 "$from" | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ]; then
    echo "$0: ${pair%%:*} is not a PNG file" >&2; status=1; continue
  fi
  size=$(stat -c %s "$from")
  if [ "$size" -gt "$most_bytes" ]; then
    echo "$0: ${pair%%:*} is $size bytes, above the limit of $most_bytes" >&2; status=1; continue
  fi
  cp "$from" "$to.tmp" && mv "$to.tmp" "$to"
  echo "wrote $to ($size bytes)"
done
exit "$status"
