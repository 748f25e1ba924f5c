#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The systemd unit, checked offline: `systemd-analyze verify` (syntax, directives, that ExecStart
# exists), `systemd-analyze security --offline=yes` (exposure at most 2.0), and that the exit code
# it refuses to restart on is the daemon's EX_CONFIG. There is no systemd as PID 1 on this machine,
# so the unit is never started here: what needs a running manager (start, the watchdog kill, a
# reload through systemctl) is covered by notify_test.py standing in for systemd.
# The per-camera template (TEMPLATE, edgetrackd@.service) gets the same checks on an instance, and
# must be the unit but for its Description and ExecStart.
# edgetrack-fuser's unit (FUSER_UNIT, running FUSER) gets the verify and security checks too.
# Needs: EDGETRACKD, UNIT, TEMPLATE, EXIT_CODES_H, FUSER, FUSER_UNIT.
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

# The template: an instance verified and rated like the unit, and no other difference from it.
sed "s|/usr/bin/edgetrackd|$EDGETRACKD|" "$TEMPLATE" >"$tmp/unit/edgetrackd@.service"
if systemd-analyze verify "$tmp/unit/edgetrackd@cam0.service" >"$tmp/verify.out" 2>&1 &&
  ! grep -qi "unknown\|invalid\|failed\|error" "$tmp/verify.out"; then
  pass "systemd-analyze verify edgetrackd@cam0: no complaint"
else
  fail "systemd-analyze verify edgetrackd@cam0: $(cat "$tmp/verify.out")"
fi
sed 's/^WatchdogSec=/WatchdogSecs=/' "$tmp/unit/edgetrackd@.service" >"$tmp/unit/typo@.service"
systemd-analyze verify "$tmp/unit/typo@cam0.service" >"$tmp/typo.out" 2>&1
grep -q "Unknown key.*'WatchdogSecs'" "$tmp/typo.out" &&
  pass "negative control: verify of an instance reads its template" ||
  fail "negative control: verify of typo@cam0 said: $(cat "$tmp/typo.out")"
systemd-analyze security --offline=yes --threshold=20 "$tmp/unit/edgetrackd@cam0.service" \
  >"$tmp/security.out" 2>&1 && pass "edgetrackd@cam0: exposure $(sed -n \
  's/.*Overall exposure level for edgetrackd@cam0.service: \([0-9.]*\).*/\1/p' \
  "$tmp/security.out") (at most 2.0)" || fail "edgetrackd@cam0: $(tail -3 "$tmp/security.out")"
grep -qF 'ExecStart=/usr/bin/edgetrackd --config /etc/edgetrack/%i.toml' "$TEMPLATE" &&
  pass "the template reads /etc/edgetrack/INSTANCE.toml" || fail "the template's ExecStart"
body() { sed -n '/^\[Unit\]/,$p' "$1" | grep -v -e '^Description=' -e '^ExecStart='; }
if diff <(body "$UNIT") <(body "$TEMPLATE") >"$tmp/diff.out"; then
  pass "the template is the unit but for Description and ExecStart"
else
  fail "the template and the unit differ: $(cat "$tmp/diff.out")"
fi

# The camera drop-in (examples/camera.conf): loads cleanly, and waits for the camera at start
# without binding the service to it (the daemon reconnects a replugged camera by itself).
dropin=$(dirname "$UNIT")/examples/camera.conf
mkdir -p "$tmp/dropin/edgetrackd.service.d"
cp "$tmp/unit/edgetrackd.service" "$tmp/dropin/"
cp "$dropin" "$tmp/dropin/edgetrackd.service.d/"
if SYSTEMD_UNIT_PATH="$tmp/dropin:" systemd-analyze verify "$tmp/dropin/edgetrackd.service" \
  >"$tmp/verify.out" 2>&1 && ! grep -qi "unknown\|invalid\|failed\|error" "$tmp/verify.out"; then
  pass "systemd-analyze verify with camera.conf: no complaint"
else
  fail "systemd-analyze verify with camera.conf: $(cat "$tmp/verify.out")"
fi
grep -q '^BindsTo=' "$dropin" && fail "camera.conf binds the service to the camera (BindsTo=)" ||
  pass "camera.conf does not stop the service on unplug (no BindsTo=)"
grep -q '^Wants=dev-edgetrack-camera0.device$' "$dropin" &&
  grep -q '^After=dev-edgetrack-camera0.device$' "$dropin" &&
  pass "camera.conf waits for the camera (Wants= and After=)" || fail "camera.conf: no Wants=/After="

for key in Type=notify WatchdogSec= Restart=on-failure StartLimitBurst= StartLimitIntervalSec= \
  DynamicUser=yes SupplementaryGroups=video DevicePolicy=closed "DeviceAllow=char-video4linux" \
  "DeviceAllow=char-media" "DeviceAllow=char-dma_heap" ProtectSystem=strict ProtectHome=yes \
  PrivateTmp=yes NoNewPrivileges=yes "CapabilityBoundingSet=" "RestrictAddressFamilies=AF_INET AF_UNIX" \
  SystemCallFilter=@system-service ExecReload=; do
  grep -q "^$key" "$UNIT" && pass "unit sets $key" || fail "unit lacks $key"
done
# edgetrack-fuser's unit: verified, rated at most 2.0, Type=notify with a watchdog, no devices.
sed "s|/usr/bin/edgetrack-fuser|$FUSER|" "$FUSER_UNIT" >"$tmp/unit/edgetrack-fuser.service"
if systemd-analyze verify "$tmp/unit/edgetrack-fuser.service" >"$tmp/verify.out" 2>&1 &&
  ! grep -qi "unknown\|invalid\|failed\|error" "$tmp/verify.out"; then
  pass "systemd-analyze verify edgetrack-fuser: no complaint"
else
  fail "systemd-analyze verify edgetrack-fuser: $(cat "$tmp/verify.out")"
fi
systemd-analyze security --offline=yes --threshold=20 "$tmp/unit/edgetrack-fuser.service" \
  >"$tmp/security.out" 2>&1 && pass "edgetrack-fuser: exposure $(sed -n \
  's/.*Overall exposure level for edgetrack-fuser.service: \([0-9.]*\).*/\1/p' \
  "$tmp/security.out") (at most 2.0)" || fail "edgetrack-fuser: $(tail -3 "$tmp/security.out")"
for key in Type=notify WatchdogSec= Restart=on-failure DynamicUser=yes DevicePolicy=closed \
  PrivateDevices=yes ProtectSystem=strict NoNewPrivileges=yes "CapabilityBoundingSet=" \
  MemoryDenyWriteExecute=yes "RestrictAddressFamilies=AF_INET AF_UNIX" IPAddressDeny=any \
  SystemCallFilter=@system-service; do
  grep -q "^$key" "$FUSER_UNIT" && pass "fuser unit sets $key" || fail "fuser unit lacks $key"
done

code=$(sed -n 's/.*kExitConfig = \([0-9]*\);.*/\1/p' "$EXIT_CODES_H")
grep -q "^RestartPreventExitStatus=$code\$" "$UNIT" &&
  pass "RestartPreventExitStatus=$code is the daemon's kExitConfig" ||
  fail "RestartPreventExitStatus is not kExitConfig ($code)"
grep -q "^RestartPreventExitStatus=$code\$" "$FUSER_UNIT" &&
  pass "the fuser unit's RestartPreventExitStatus=$code is kExitConfig" ||
  fail "the fuser unit's RestartPreventExitStatus is not kExitConfig ($code)"
finish
