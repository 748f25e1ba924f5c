#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# edgetrack view in a real browser: edgetrackd on the synthetic camera with [snapshot] on, and
# `edgetrack view`, inside a private network namespace; headless chromium loads the page, whose
# DOM must show the target and a numeric position and say the snapshot image loaded, and whose
# screenshot must not be blank. The screenshot is kept as $ARTIFACTS/view.png.
source "$(dirname "$0")/lib.sh"
if [ "${EDGETRACK_NETNS:-}" != 1 ]; then
  exec bash "$NETNS_RUN" bash "$0" "$@"
fi
chromium=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium" ]; then
  echo "SKIP: no chromium (tools/install-deps.sh installs Debian's)"
  exit 77
fi
py=/usr/bin/python3
[ -x "$py" ] || py=python3
artifacts=${ARTIFACTS:-$tmp}
mkdir -p "$artifacts"

cat >"$tmp/daemon.toml" <<'TOML'
[daemon]
status_period_s = 0.5
[source]
kind = "sim"
[source.sim]
fps = 15
motion = "scripted"
distance_m = 0.3
[[target]]
id = 7
[snapshot]
enabled = true
period_s = 0.5
max_width = 640
jpeg_quality = 80
[lcm]
url = "udpm://239.255.76.67:7667?ttl=0"
TOML

"$EDGETRACKD" --config "$tmp/daemon.toml" 2>"$tmp/daemon.err" &
daemon=$!
"$EDGETRACK" view --listen 127.0.0.1:0 --url "udpm://239.255.76.67:7667?ttl=0" \
  >"$tmp/view.out" 2>"$tmp/view.err" &
view=$!
cleanup() {
  kill -TERM "$view" "$daemon" 2>/dev/null
  wait "$view" "$daemon" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT

# The server prints its address once it listens (port 0: any free one).
url=
for _ in $(seq 100); do
  url=$(grep -o 'http://127.0.0.1:[0-9]*/' "$tmp/view.out" | head -1)
  [ -n "$url" ] && break
  sleep 0.1
done
[ -n "$url" ] && pass "view listens on $url" || { fail "view did not start: $(cat "$tmp/view.err")"; finish; exit 1; }

# Wait until poses and a snapshot have arrived (the daemon's renderer needs a few seconds).
ready=0
for _ in $(seq 120); do
  if "$py" - "$url" <<'PY' 2>/dev/null; then ready=1; break; fi
import json, sys, urllib.request
s = json.load(urllib.request.urlopen(sys.argv[1] + "state.json", timeout=2))
sys.exit(0 if s["targets"] and s["snapshot"]["count"] > 0 and s["status"] else 1)
PY
  sleep 0.5
done
[ $ready = 1 ] && pass "state.json has a target, a status and a snapshot" || {
  fail "state.json never complete: $(curl -s "${url}state.json" | head -c 400)"
  sed 's/^/     | /' "$tmp/daemon.err" | tail -10
}
if "$py" - "$url" <<'PY' >"$tmp/snap" 2>&1; then
import io, sys, urllib.request
from PIL import Image
im = Image.open(io.BytesIO(urllib.request.urlopen(sys.argv[1] + "snapshot.jpg", timeout=2).read()))
assert im.format == "JPEG" and im.size == (640, 360), (im.format, im.size)
print(im.size)
PY
  pass "snapshot.jpg is a 640x360 JPEG"
else fail "snapshot.jpg: $(cat "$tmp/snap")"; fi

browser=("$chromium" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage
  --no-first-run --user-data-dir="$tmp/chromium" --window-size=1280,900
  --virtual-time-budget=8000)
timeout 120 "${browser[@]}" --dump-dom "$url" >"$tmp/dom.html" 2>"$tmp/chromium.err"
if grep -q 'id="target-7"' "$tmp/dom.html"; then pass "the DOM shows target 7"; else
  fail "no target 7 in the DOM"
  sed 's/^/     | /' "$tmp/chromium.err" | tail -10
fi
if grep -Eq '<td class="position">-?[0-9]+\.[0-9]+ +-?[0-9]+\.[0-9]+ +-?[0-9]+\.[0-9]+</td>' "$tmp/dom.html"; then
  pass "the DOM shows a numeric position: $(grep -Eo '<td class="position">[^<]*' "$tmp/dom.html" | head -1 | cut -d'>' -f2)"
else fail "no numeric position in the DOM"; fi
expect_in "$tmp/dom.html" 'data-snapshot-loaded="1"' "the page's snapshot image loaded"
expect_in "$tmp/dom.html" 'RUNNING' "the page shows the daemon's state"

timeout 120 "${browser[@]}" --screenshot="$artifacts/view.png" "$url" >/dev/null 2>>"$tmp/chromium.err"
if "$py" - "$artifacts/view.png" >"$tmp/shot" 2>&1 <<'PY'; then
import sys
from PIL import Image, ImageStat
im = Image.open(sys.argv[1]).convert("L")
assert im.size == (1280, 900), im.size
sd = ImageStat.Stat(im).stddev[0]
colours = len(im.getcolors(1 << 16) or [])
assert sd > 10 and colours > 50, f"blank: stddev {sd:.1f}, {colours} grey levels"
print(f"stddev {sd:.1f}, {colours} grey levels")
PY
  pass "the screenshot is not blank ($(cat "$tmp/shot")): $artifacts/view.png"
else fail "screenshot $artifacts/view.png: $(cat "$tmp/shot")"; fi
echo "screenshot: $artifacts/view.png"
kill -0 "$view" 2>/dev/null && pass "view still running" || fail "view exited"
finish
