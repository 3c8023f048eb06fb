#!/usr/bin/env bash
# Remakes every picture in docs/ from this build, with the commands the
# README's captions quote. Needs EGL (Mesa's software one will do) and, for
# the window's screenshot, xvfb-run.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
chahan=target/release/chahan
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# one frame of `recording` at `t` (extra render flags after) into docs/NAME.png
frame() {
  local name=$1 recording=$2 t=$3
  shift 3
  "$chahan" render "recordings/$recording.jsonl" --out "$tmp/$name" --at "$t" "$@" >/dev/null
  cp "$tmp/$name/frame_00000.png" "docs/$name.png"
}

frame resting tosses 1.0
frame in_the_air tosses 2.05
frame debug_layers tosses 2.15 --layers voxels,labels,regions
echo '{"heightfield_cells": 21, "field_layers": 23}' >"$tmp/21.json"
echo '{"heightfield_cells": 81, "field_layers": 83}' >"$tmp/81.json"
frame tilted_21 flip 2.17 --scene "$tmp/21.json"
frame tilted_81 flip 2.17 --scene "$tmp/81.json"
frame pouring flip 2.22
frame chef chef 4.1
frame wok_in_the_air wok 4.08
frame wok_after wok 9.5
# the report's plots, from this build's full report
"$chahan" report --out "$tmp/report" >/dev/null
for plot in work_precision cost_per_cells; do
  cp "$tmp/report/$plot.png" "docs/$plot.png"
done
xvfb-run -a "$chahan" replay recordings/tosses.jsonl --speed 0.25 \
  --screenshot docs/window.png --screenshot-after 8.55 >/dev/null
xvfb-run -a "$chahan" play --emulate --remote-model rvl-cnt-01-tr --script chef \
  --screenshot docs/panel.png --screenshot-after 5 >/dev/null
echo "remade: $(ls docs/*.png | tr '\n' ' ')"
