#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Bad configuration files are refused before the daemon starts, with the file, line and key named.
source "$(dirname "$0")/lib.sh"

good='[source]
kind = "sim"
[[target]]
id = 1
'
conf() { printf '%s' "$2" >"$tmp/$1.toml"; echo "$tmp/$1.toml"; }

f=$(conf good "$good")
expect_exit 0 "a good file passes --check-config" -- "$EDGETRACKD" --check-config "$f"
expect_in "$tmp/out" 'inner_corners = [9, 6]' "--check-config prints the effective configuration"

f=$(conf unknown "$good"'colour = "red"
')
expect_exit 78 "unknown key refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "unknown.toml:5: target[0].colour: unknown key" "unknown key named with its line"

f=$(conf fx '[source]
kind = "sim"
[camera]
calibration = "cam.yaml"
[[target]]
id = 1
')
cat >"$tmp/cam.yaml" <<'YAML'
%YAML:1.0
---
image_width: 1920
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ -935.3, 0., 959.5, 0., 935.3, 539.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
YAML
expect_exit 78 "fx <= 0 in the calibration refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "fx" "fx named"

f=$(conf nan "$good"'square_size_m = nan
')
expect_exit 78 "NaN refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "target[0].square_size_m: must be a finite number" "NaN named"

f=$(conf zero "$good"'square_size_m = 0
')
expect_exit 78 "square size 0 refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "target[0].square_size_m" "square size named"

f=$(conf symmetric "$good"'inner_corners = [8, 6]
')
expect_exit 78 "symmetric board refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "180 degrees" "symmetric board explained"

f=$(conf syntax '[source
kind = ')
expect_exit 78 "TOML syntax error refused" -- "$EDGETRACKD" --config "$f"
expect_in "$tmp/err" "syntax.toml" "syntax error names the file"

expect_exit 78 "missing file refused" -- "$EDGETRACKD" --config "$tmp/nonexistent.toml"
expect_in "$tmp/err" "cannot open" "missing file explained"

f=$(conf url "$good"'[lcm]
url = "udpm://239.255.76.67:7667?tll=1"
')
expect_exit 78 "bad LCM url refused by --check-config" -- "$EDGETRACKD" --check-config "$f"
expect_in "$tmp/err" 'url.toml:6: lcm.url: "udpm://239.255.76.67:7667?tll=1": unknown udpm option' \
  "bad LCM url named with its line"

expect_exit 64 "no --config is a usage error" -- "$EDGETRACKD"

expect_exit 0 "--version" -- "$EDGETRACKD" --version
expect_in "$tmp/out" "edgetrackd" "--version names the program"
finish
