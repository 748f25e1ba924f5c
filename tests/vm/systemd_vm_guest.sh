#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs inside the systemd VM (systemd_vm_run.sh), as root, with systemd as PID 1: installs the
# .deb, starts edgetrackd.service on the synthetic camera and checks what only a real manager
# shows: READY=1 makes it active, the watchdog kills a stalled daemon and systemd restarts it, a
# reload applies a new config and a bad one is refused while the old one runs, a bad config at
# start is not restarted (RestartPreventExitStatus), the hardening is in force on the process,
# stop is clean; poses reach a subscriber over LCM on the VM's loopback.
#
#   systemd_vm_guest.sh DEB SOURCE_DIR
source "$2/tests/apps/lib.sh"
# Output goes to the serial console, a tty: systemctl and journalctl would start a pager there.
export SYSTEMD_PAGER=cat SYSTEMD_COLORS=0
deb=$1
unit=edgetrackd.service
[ "$(cat /proc/1/comm)" = systemd ] && pass "PID 1 is systemd ($(systemctl --version | head -1))" ||
  fail "PID 1 is $(cat /proc/1/comm), not systemd"
echo "timing: test script started at $(cut -d' ' -f1 /proc/uptime) s after the kernel started"
systemctl is-system-running --wait >/dev/null 2>&1
echo "timing: $(systemd-analyze time 2>&1 | head -1)"
failed_units=$(systemctl list-units --failed --plain --no-legend | awk '{print $1}' | tr '\n' ' ')
[ -z "$failed_units" ] && pass "boot: no failed units" || fail "boot: failed units: $failed_units"

now() { cut -d' ' -f1 /proc/uptime; }
prop() { systemctl show -p "$1" --value "$unit"; }
# wait_for SECONDS CMD...: polls CMD every 0.2 s until it succeeds; fails after SECONDS.
wait_for() {
  local deadline
  deadline=$(python3 -c "print($(now) + $1)")
  shift
  until "$@"; do
    python3 -c "import sys; sys.exit(0 if $(now) < $deadline else 1)" || return 1
    sleep 0.2
  done
}
journal_has() { journalctl -u "$unit" -o cat --no-pager | grep -qF -- "$1"; }
# poses N: N poses from `edgetrack monitor` (a separate LCM subscriber) within 60 s; their
# target ids, one a line, in $tmp/ids.
poses() {
  edgetrack monitor --json --timeout 60 --count "$1" --min-poses "$1" >"$tmp/monitor.out" \
    2>"$tmp/monitor.err"
  local rc=$?
  python3 -c '
import json, sys
for line in open(sys.argv[1]):
    m = json.loads(line)
    if m.get("type") == "pose": print(m["target_id"])' "$tmp/monitor.out" >"$tmp/ids"
  return $rc
}

# LCM's default URL is multicast with ttl=0: the VM's loopback needs a multicast route.
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo

# --- Install the package, as an operator would. ---
t=$(now)
if dpkg -i "$deb" >"$tmp/dpkg.out" 2>&1; then
  pass "dpkg -i $(basename "$deb") ($(python3 -c "print(f'{$(now) - $t:.1f}')") s)"
else
  fail "dpkg -i: $(tail -5 "$tmp/dpkg.out")"
fi
[ "$(systemctl show -p FragmentPath --value $unit)" = /lib/systemd/system/$unit ] ||
  [ "$(systemctl show -p FragmentPath --value $unit)" = /usr/lib/systemd/system/$unit ] &&
  pass "systemd knows the installed unit (postinst daemon-reload)" ||
  fail "unit not loaded: $(systemctl show -p LoadState,FragmentPath $unit | tr '\n' ' ')"
[ "$(systemctl is-enabled $unit 2>&1)" = disabled ] && pass "installed, not enabled" ||
  fail "is-enabled says $(systemctl is-enabled $unit 2>&1)"

# The operator's configuration: the synthetic camera at a size TCG renders quickly.
conf=/etc/edgetrack/edgetrackd.toml
write_config() {  # write_config TARGET_ID [EXTRA_DAEMON_LINE]
  cat >"$conf" <<TOML
[daemon]
status_period_s = 0.5
${2:-}
[source]
kind = "sim"
[source.sim]
width = 640
height = 480
fps = 10
distance_m = 0.25
depth_amplitude_m = 0.0
[[target]]
id = $1
inner_corners = [9, 6]
square_size_m = 0.008
TOML
}
write_config 1
# Under TCG on a loaded machine a frame-loop iteration (llvmpipe rendering, a full search) has
# taken more than the unit's 10 s: systemd then killed it on its own (measured: 3 restarts in 3
# minutes). The VM gives it 30 s, as an operator of a slow machine would, with a drop-in.
mkdir -p /etc/systemd/system/$unit.d
printf '[Service]\nWatchdogSec=30s\n' >/etc/systemd/system/$unit.d/vm.conf
systemctl daemon-reload
edgetrackd --check-config "$conf" >/dev/null 2>&1 && pass "the VM's config passes --check-config" ||
  fail "--check-config: $(edgetrackd --check-config "$conf" 2>&1 | tail -3)"

# --- Start: systemctl start returns once the daemon said READY=1 (Type=notify). ---
t=$(now)
systemctl start $unit
rc=$?
start_s=$(python3 -c "print(f'{$(now) - $t:.2f}')")
echo "timing: systemctl start took $start_s s (returns on READY=1)"
[ $rc -eq 0 ] && pass "systemctl start $unit" || fail "systemctl start: exit $rc"
[ "$(prop ActiveState)/$(prop SubState)" = active/running ] && pass "active/running after start" ||
  fail "state $(prop ActiveState)/$(prop SubState)"
pid=$(prop MainPID)
[ "$pid" -gt 0 ] && pass "MainPID $pid" || fail "MainPID $pid"
if [ "$(prop ActiveState)" != active ]; then
  echo "--- the unit did not start: its journal ---"
  journalctl -u $unit --no-pager -o short-monotonic | tail -30
  finish
  exit
fi
[ "$(prop NRestarts)" = 0 ] && pass "NRestarts 0" || fail "NRestarts $(prop NRestarts)"
[ "$(prop WatchdogUSec)" = 30s ] && pass "WatchdogUSec 30s (the VM's drop-in)" ||
  fail "WatchdogUSec $(prop WatchdogUSec)"
wait_for 30 sh -c "systemctl show -p StatusText --value $unit | grep -q ." &&
  pass "StatusText: $(prop StatusText)" || fail "no StatusText"
if poses 10 && [ "$(sort -u "$tmp/ids")" = 1 ]; then
  pass "10 poses of target 1 reached a subscriber over udpm on the VM's loopback"
else
  fail "poses: $(cat "$tmp/monitor.err" | tail -3) ids $(sort -u "$tmp/ids" | tr '\n' ' ')"
  echo "--- no poses from the unit: its state and journal ---"
  systemctl show -p ActiveState,SubState,Result,NRestarts,ExecMainStatus,ExecMainCode,StatusText $unit
  journalctl -u $unit --no-pager -o short-monotonic | tail -40
  echo "--- the same daemon and config outside systemd, 30 s ---"
  systemctl stop $unit
  timeout 30 edgetrackd --config "$conf" 2>&1 | tail -15 &
  poses 5 && echo "outside systemd: 5 poses arrived" || echo "outside systemd: no poses either"
  wait
  finish
  exit
fi

# --- The hardening, on the running process (not just the unit file). ---
pid=$(prop MainPID)  # the one running now
user=$(ps -o user= -p "$pid")
[ -n "$user" ] && [ "$user" != root ] && pass "runs as dynamic user '$user' (uid $(ps -o uid= -p "$pid" | tr -d ' '))" ||
  fail "runs as '$user'"
grep -q '^CapEff:[[:space:]]*0000000000000000' /proc/"$pid"/status && pass "no effective capabilities" ||
  fail "$(grep CapEff /proc/"$pid"/status)"
grep -q '^CapBnd:[[:space:]]*0000000000000000' /proc/"$pid"/status && pass "empty bounding set" ||
  fail "$(grep CapBnd /proc/"$pid"/status)"
grep -q '^NoNewPrivs:[[:space:]]*1' /proc/"$pid"/status && pass "NoNewPrivs 1" || fail "NoNewPrivs 0"
grep -q '^Seccomp:[[:space:]]*2' /proc/"$pid"/status && pass "seccomp filter in force" ||
  fail "$(grep Seccomp /proc/"$pid"/status)"
[ "$(readlink /proc/"$pid"/ns/mnt)" != "$(readlink /proc/1/ns/mnt)" ] &&
  pass "own mount namespace (ProtectSystem/PrivateTmp)" || fail "shares PID 1's mount namespace"
# The device cgroup program lets only camera devices through: the daemon's cgroup says so.
[ -n "$(prop IPIngressBytes)" ] && echo "info: IP accounting $(prop IPEgressBytes) bytes out"
systemd-analyze security $unit --no-pager >"$tmp/security.out" 2>&1
exposure=$(sed -n 's/.*Overall exposure level for edgetrackd.service: \([0-9.]*\).*/\1/p' "$tmp/security.out")
[ -n "$exposure" ] && python3 -c "import sys; sys.exit(0 if float('$exposure') <= 2.0 else 1)" &&
  pass "systemd-analyze security (the running unit): exposure $exposure" ||
  fail "exposure '$exposure': $(tail -2 "$tmp/security.out")"

# --- Reload: a new target id, applied in place (same process). ---
write_config 2
systemctl reload $unit
rc=$?
[ $rc -eq 0 ] && pass "systemctl reload" || fail "systemctl reload: exit $rc"
wait_for 30 journal_has "reloaded $conf" && pass "daemon logged 'reloaded $conf'" ||
  fail "no 'reloaded' line in the journal"
wait_for 30 sh -c "[ \"\$(systemctl show -p SubState --value $unit)\" = running ]" &&
  [ "$(prop ActiveState)" = active ] && pass "active/running after reload" ||
  fail "state after reload $(prop ActiveState)/$(prop SubState)"
[ "$(prop MainPID)" = "$pid" ] && pass "same MainPID after reload (no restart)" ||
  fail "MainPID changed $pid -> $(prop MainPID)"
if poses 10 && [ "$(sort -u "$tmp/ids")" = 2 ]; then pass "after reload: poses of target 2 only"; else
  fail "after reload ids: $(sort -u "$tmp/ids" | tr '\n' ' ') $(tail -2 "$tmp/monitor.err")"
fi

# --- A bad config on reload: refused, the running one stays. ---
write_config 3 "no_such_key = 1"
systemctl reload $unit
wait_for 30 journal_has "reload refused" && pass "bad config on reload: 'reload refused' logged" ||
  fail "no 'reload refused' line"
journalctl -u $unit -o cat --no-pager | grep -F "reload refused" | tail -1 | sed 's/^/     | /'
wait_for 10 sh -c "systemctl show -p StatusText --value $unit | grep -q 'reload refused'" &&
  pass "StatusText says the reload was refused" || fail "StatusText: $(prop StatusText)"
[ "$(prop ActiveState)" = active ] && [ "$(prop MainPID)" = "$pid" ] &&
  pass "still active, same process, after the refused reload" ||
  fail "after refused reload: $(prop ActiveState) pid $(prop MainPID)"
if poses 5 && [ "$(sort -u "$tmp/ids")" = 2 ]; then pass "the old config (target 2) keeps running"; else
  fail "after refused reload ids: $(sort -u "$tmp/ids" | tr '\n' ' ')"
fi
write_config 2

# --- The watchdog: a stalled daemon (SIGSTOP) stops pinging; systemd kills and restarts it. ---
pid=$(prop MainPID)
restarts=$(prop NRestarts)
t=$(now)
kill -STOP "$pid"
if wait_for 90 sh -c "[ \"\$(systemctl show -p NRestarts --value $unit)\" = $((restarts + 1)) ] &&
    [ \"\$(systemctl show -p SubState --value $unit)\" = running ]"; then
  pass "watchdog: restarted after a stall ($(python3 -c "print(f'{$(now) - $t:.1f}')") s after SIGSTOP; WatchdogSec 30 s, RestartSec 2 s)"
else
  fail "watchdog: NRestarts $(prop NRestarts), state $(prop ActiveState)/$(prop SubState)"
fi
journal_has "Watchdog timeout" && pass "journal: systemd's 'Watchdog timeout'" ||
  fail "no 'Watchdog timeout' in the journal"
journalctl -u $unit --no-pager | grep -iE "watchdog timeout|killing|restart" | tail -3 | sed 's/^/     | /'
newpid=$(prop MainPID)
[ "$newpid" -gt 0 ] && [ "$newpid" != "$pid" ] && pass "new MainPID $newpid" ||
  fail "MainPID $newpid (old $pid)"
if poses 5 && [ "$(sort -u "$tmp/ids")" = 2 ]; then pass "poses flow again after the restart"; else
  fail "after restart: $(tail -2 "$tmp/monitor.err")"
fi

# --- Stop: SIGTERM, STOPPING=1, a clean exit. ---
t=$(now)
systemctl stop $unit
echo "timing: systemctl stop took $(python3 -c "print(f'{$(now) - $t:.2f}')") s"
[ "$(prop ActiveState)" = inactive ] && pass "inactive after stop" || fail "after stop: $(prop ActiveState)"
[ "$(prop Result)" = success ] && [ "$(prop ExecMainStatus)" = 0 ] &&
  pass "stop: Result success, exit 0" || fail "stop: Result $(prop Result), exit $(prop ExecMainStatus)"

# --- A bad config at start: exit 78 (EX_CONFIG), and systemd does not restart it. ---
systemctl reset-failed $unit 2>/dev/null
write_config 4 "no_such_key = 1"
systemctl start $unit >/dev/null 2>&1 && fail "start with a bad config succeeded" ||
  pass "start with a bad config fails"
sleep 5  # longer than RestartSec: a restart would have happened by now
[ "$(prop ExecMainStatus)" = 78 ] && pass "exit status 78 (EX_CONFIG)" ||
  fail "exit status $(prop ExecMainStatus)"
[ "$(prop NRestarts)" = 0 ] && [ "$(prop ActiveState)" = failed ] &&
  pass "not restarted (RestartPreventExitStatus=78): failed, NRestarts 0" ||
  fail "bad config: $(prop ActiveState), NRestarts $(prop NRestarts)"
journalctl -u $unit -o cat --no-pager | grep -F "no_such_key" | tail -1 | sed 's/^/     | /'

echo "--- journal of $unit (last 25 lines) ---"
journalctl -u $unit --no-pager -o short-monotonic | tail -25
echo "timing: test script ended at $(cut -d' ' -f1 /proc/uptime) s"
finish
