#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs one reduced preset (presets/ctest/NAME.toml) under a profile with --check: fails when any
# of the preset's accuracy targets is missed, and checks the files a sweep must write.
source "$(dirname "$0")/../apps/lib.sh"
name=$1
profile=${2:-clean}
out="$tmp/sweep"
"$EDGETRACK" sweep --preset-file "$PRESETS/ctest/$name.toml" --profile "$profile" --out "$out" --check \
  >"$tmp/stdout" 2>"$tmp/stderr"
rc=$?
cat "$tmp/stdout"
if [ "$rc" -eq 0 ]; then pass "$name ($profile) meets its targets"; else
  fail "$name ($profile): exit $rc"
  sed 's/^/     | /' "$tmp/stderr" | head -20
fi
# A second run writes the same estimates: the chain is deterministic. It also plots, and the
# plots must come out (tools/plot_sweep.py, matplotlib).
cp "$out/samples.csv" "$tmp/first.csv"
"$EDGETRACK" sweep --preset-file "$PRESETS/ctest/$name.toml" --profile "$profile" \
  --out "$out" --plot >"$tmp/plot.log" 2>&1
plot_rc=$?
if cut -d, -f1-36 "$tmp/first.csv" | cmp -s - <(cut -d, -f1-36 "$out/samples.csv"); then
  pass "a second run gives identical estimates"
else
  fail "a second run gave other estimates"
fi
pngs=$(find "$out" -name '*.png' | wc -l)
want=1
[ "$name" = repeat ] && want=0 # one pose: nothing to plot against
if [ "$plot_rc" -eq 0 ] && [ "$pngs" -ge "$want" ]; then pass "plotted ($pngs PNG files)"; else
  fail "plotting: exit $plot_rc, $pngs PNG files"
  grep -v '^|' "$tmp/plot.log" | tail -5 | sed 's/^/     | /'
fi
for f in samples.csv summary.csv summary.md targets.txt; do
  [ -s "$out/$f" ] && pass "wrote $f" || fail "no $f"
done
rows=$(($(wc -l <"$out/samples.csv") - 1))
[ "$rows" -ge 10 ] && pass "$rows samples in the CSV" || fail "only $rows samples in the CSV"
head -1 "$out/samples.csv" | grep -q 'err_x_mm,.*read_noise_sigma,.*k1,' &&
  pass "CSV has errors and render settings" || fail "CSV header lacks columns"
if grep -q MISSED "$out/targets.txt"; then fail "targets.txt reports a missed target"; else
  pass "targets.txt: all met"
fi
finish
