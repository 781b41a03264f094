#!/usr/bin/env bash
# Runs the real inspector window under Xvfb on the bundled sample, steps through its frames with
# the Next / Previous buttons, and saves screenshots plus the app's timing lines in OUT.
# Needs: apt-get install xvfb xdotool imagemagick; a built release binary (cargo build --release).
set -euo pipefail
out="${1:?usage: tests/xvfb/screenshot.sh OUT}"
mkdir -p "$out"
cd "$(dirname "$0")/../.."
export DISPLAY=:97 WGPU_BACKEND="${WGPU_BACKEND:-vulkan}" OCC3D_STUDIO_TIMINGS=1
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
Xvfb "$DISPLAY" -screen 0 1600x1000x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true' EXIT
sleep 1
./target/release/occ3d-studio 2>"$out/timings.txt" &
app=$!
sleep 4
import -window root "$out/frame-1.png"
# The Next and Previous buttons of the navigator at the default window size.
for i in 2 3 4; do
    xdotool mousemove 112 84 click 1
    sleep 2
    import -window root "$out/frame-$i.png"
done
xdotool mousemove 40 84 click 1
sleep 2
kill $app
grep shown "$out/timings.txt" || true
