#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The systemd unit, checked offline: `systemd-analyze verify` (syntax, directives, that ExecStart
# exists), `systemd-analyze security --offline=yes` (exposure at most 2.0), and that the exit code
# it refuses to restart on is the daemon's EX_CONFIG. There is no systemd as PID 1 on this machine,
# so the unit is never started here: what needs a running manager (start, the watchdog kill, a
# reload through systemctl) is covered by notify_test.py standing in for systemd.
# Needs: EDGETRACKD, UNIT, EXIT_CODES_H.
source "$(dirname "$0")/../apps/lib.sh"
if ! command -v systemd-analyze >/dev/null; then
  echo "SKIP: systemd-analyze missing (apt install systemd; tools/install-deps.sh does)"
  exit 77
fi

# The unit names /usr/bin/edgetrackd; verify a copy that runs this build's daemon instead.
mkdir -p "$tmp/unit"
sed "s|/usr/bin/edgetrackd|$EDGETRACKD|" "$UNIT" >"$tmp/unit/edgetrackd.service"
if systemd-analyze verify "$tmp/unit/edgetrackd.service" >"$tmp/verify.out" 2>&1 &&
  ! grep -qi "unknown\|invalid\|failed\|error" "$tmp/verify.out"; then
  pass "systemd-analyze verify: no complaint"
else
  fail "systemd-analyze verify: $(cat "$tmp/verify.out")"
fi
# Negative control: the same check must catch a typo in a directive.
sed 's/^WatchdogSec=/WatchdogSecs=/' "$tmp/unit/edgetrackd.service" >"$tmp/unit/typo.service"
systemd-analyze verify "$tmp/unit/typo.service" >"$tmp/typo.out" 2>&1
grep -q "Unknown key.*'WatchdogSecs'" "$tmp/typo.out" &&
  pass "negative control: verify catches a misspelt directive" ||
  fail "negative control: verify said: $(cat "$tmp/typo.out")"

systemd-analyze security --offline=yes "$tmp/unit/edgetrackd.service" >"$tmp/security.out" 2>&1
exposure=$(sed -n 's/.*Overall exposure level for edgetrackd.service: \([0-9.]*\).*/\1/p' \
  "$tmp/security.out")
if [ -n "$exposure" ] && python3 -c "import sys; sys.exit(0 if float('$exposure') <= 2.0 else 1)"; then
  pass "systemd-analyze security --offline=yes: exposure $exposure (at most 2.0)"
else
  fail "exposure '$exposure' above 2.0 or unread: $(tail -3 "$tmp/security.out")"
fi
systemd-analyze security --offline=yes --threshold=20 "$tmp/unit/edgetrackd.service" >/dev/null 2>&1 &&
  pass "--threshold=20 (exposure 2.0) accepts the unit" || fail "--threshold=20 refuses the unit"
# Negative control: a threshold under the measured exposure must refuse it.
systemd-analyze security --offline=yes --threshold=5 "$tmp/unit/edgetrackd.service" >/dev/null 2>&1 &&
  fail "--threshold=5 (0.5) accepted the unit: the threshold check proves nothing" ||
  pass "negative control: --threshold=5 (0.5) refuses it"

for key in Type=notify WatchdogSec= Restart=on-failure StartLimitBurst= StartLimitIntervalSec= \
  DynamicUser=yes SupplementaryGroups=video DevicePolicy=closed "DeviceAllow=char-video4linux" \
  "DeviceAllow=char-media" "DeviceAllow=char-dma_heap" ProtectSystem=strict ProtectHome=yes \
  PrivateTmp=yes NoNewPrivileges=yes "CapabilityBoundingSet=" "RestrictAddressFamilies=AF_INET AF_UNIX" \
  SystemCallFilter=@system-service ExecReload=; do
  grep -q "^$key" "$UNIT" && pass "unit sets $key" || fail "unit lacks $key"
done
code=$(sed -n 's/.*kExitConfig = \([0-9]*\);.*/\1/p' "$EXIT_CODES_H")
grep -q "^RestartPreventExitStatus=$code\$" "$UNIT" &&
  pass "RestartPreventExitStatus=$code is the daemon's kExitConfig" ||
  fail "RestartPreventExitStatus is not kExitConfig ($code)"
finish
