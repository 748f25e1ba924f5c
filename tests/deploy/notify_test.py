#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# edgetrackd's systemd notify protocol end to end, with this script standing in for systemd.
#
# The test binds a unix datagram socket, hands it to the daemon as NOTIFY_SOCKET together with
# WATCHDOG_USEC, and reads what arrives: READY=1 with STATUS=, STATUS= updates, WATCHDOG=1 pings at
# most half the interval apart, RELOADING=1 + MONOTONIC_USEC then READY=1 on SIGHUP (for a valid
# and for an invalid new file, the latter refused while the old one keeps running), STOPPING=1 on
# SIGTERM; that the pings stop when the frame loop is stalled on purpose (the hidden test-only
# option --test-stall-after-frames); journald priority prefixes; bad configurations refused with
# exit 78 before READY; the real-time settings applied when granted.
# LCM goes to memq:// (in-process), so no network namespace is needed.
# Usage: notify_test.py EDGETRACKD
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

EDGETRACKD = sys.argv[1]
passed = 0
failed = 0


def check(ok, name, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print(f"ok   {name}")
    else:
        failed += 1
        print(f"FAIL {name}" + (f": {detail}" if detail else ""))
    sys.stdout.flush()


CONFIG = """[daemon]
status_period_s = {period}
{extra}
[source]
kind = "sim"
[source.sim]
width = 640
height = 480
fps = {fps}
motion = "static"
distance_m = 0.25
[[target]]
id = 3
{target}
[lcm]
url = "memq://"
"""


def write_config(path, period=0.5, fps=30, extra="", target=""):
    with open(path, "w") as f:
        f.write(CONFIG.format(period=period, fps=fps, extra=extra, target=target))


class Manager:
    """A stand-in for systemd: a notify socket and the daemon it watches."""

    def __init__(self, tmp, name, config, watchdog_usec=None, args=(), journal=False):
        self.path = os.path.join(tmp, name + ".sock")
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(self.path)
        self.sock.settimeout(0.2)
        self.messages = []  # (monotonic seconds, {key: value})
        self.lock = threading.Lock()
        self.stop_reading = False
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        env = dict(os.environ)
        env.pop("WATCHDOG_PID", None)
        env.pop("JOURNAL_STREAM", None)
        env["NOTIFY_SOCKET"] = self.path
        if watchdog_usec:
            env["WATCHDOG_USEC"] = str(watchdog_usec)
        self.err_path = os.path.join(tmp, name + ".err")
        self.err = open(self.err_path, "w")
        if journal:
            st = os.fstat(self.err.fileno())
            env["JOURNAL_STREAM"] = f"{st.st_dev}:{st.st_ino}"
        self.proc = subprocess.Popen([EDGETRACKD, "--config", config, *args], env=env,
                                     stdout=subprocess.DEVNULL, stderr=self.err)

    def _read(self):
        while not self.stop_reading:
            try:
                data = self.sock.recv(4096)
            except socket.timeout:
                continue
            fields = {}
            for line in data.decode().split("\n"):
                if "=" in line:
                    k, v = line.split("=", 1)
                    fields[k] = v
            with self.lock:
                self.messages.append((time.monotonic(), fields))

    def snapshot(self):
        with self.lock:
            return list(self.messages)

    def wait_for(self, key, value=None, after=0.0, timeout=30.0):
        """The first message at or after `after` with key (=value); None on timeout/exit."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for t, m in self.snapshot():
                if t >= after and key in m and (value is None or m[key] == value):
                    return t, m
            if self.proc.poll() is not None:
                time.sleep(0.3)  # let the last datagrams arrive
                for t, m in self.snapshot():
                    if t >= after and key in m and (value is None or m[key] == value):
                        return t, m
                return None
            time.sleep(0.05)
        return None

    def pings(self, start=0.0, end=float("inf")):
        return [t for t, m in self.snapshot() if m.get("WATCHDOG") == "1" and start <= t <= end]

    def stderr(self):
        self.err.flush()
        with open(self.err_path) as f:
            return f.read()

    def finish(self, timeout=15):
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            rc = "killed"
        time.sleep(0.3)
        self.stop_reading = True
        self.reader.join()
        self.sock.close()
        return rc


def max_gap(times):
    return max((b - a for a, b in zip(times, times[1:])), default=float("inf"))


def reload_cycle(mgr, label):
    """Sends SIGHUP; returns (reloading message, ready message) or Nones."""
    t0 = time.monotonic()
    mgr.proc.send_signal(signal.SIGHUP)
    rel = mgr.wait_for("RELOADING", "1", after=t0, timeout=20)
    ready = mgr.wait_for("READY", "1", after=rel[0], timeout=30) if rel else None
    check(rel is not None, f"{label}: RELOADING=1 on SIGHUP")
    if rel:
        usec = int(rel[1].get("MONOTONIC_USEC", "-1"))
        now = time.clock_gettime(time.CLOCK_MONOTONIC) * 1e6
        check(0 < now - usec < 10e6, f"{label}: MONOTONIC_USEC is CLOCK_MONOTONIC now",
              f"{usec} vs {now:.0f}")
    check(ready is not None, f"{label}: READY=1 after RELOADING=1")
    return rel, ready


def main():
    tmp = tempfile.mkdtemp(prefix="notify_test.")
    cfg = os.path.join(tmp, "daemon.toml")

    # 1. The normal life: ready, status, pings, two reloads (refused, accepted), stop.
    write_config(cfg)
    wd = 2_000_000
    mgr = Manager(tmp, "life", cfg, watchdog_usec=wd, journal=True)
    ready = mgr.wait_for("READY", "1")
    check(ready is not None, "READY=1 once the pipeline runs", mgr.stderr()[-2000:])
    if ready is None:
        mgr.proc.kill()
        mgr.finish()
        return
    check(ready[1].get("STATUS", "").startswith(("STARTING", "RUNNING")),
          "READY=1 carries a STATUS= line", str(ready[1]))
    time.sleep(3.0)
    statuses = [m["STATUS"] for t, m in mgr.snapshot() if "STATUS" in m and "READY" not in m]
    check(any("frames/s" in s and "dropped" in s for s in statuses),
          "STATUS= updates carry the state, rates and drops", str(statuses[-2:]))
    check(any(s.startswith("RUNNING") for s in statuses), "STATUS= says RUNNING", str(statuses))
    p = mgr.pings(ready[0])
    check(len(p) >= 3, f"watchdog pings while frames flow ({len(p)} in 3 s)")

    with open(cfg, "a") as f:
        f.write("[camera]\ncolour = \"red\"\n")
    rel, _ = reload_cycle(mgr, "invalid new file")
    err = mgr.stderr()
    check("<3>reload refused, the running configuration stays in use" in err,
          "the invalid file is refused with an error line (journald priority 3)", err[-1500:])
    check("colour" in err, "the refusal names the key")
    t_after = time.monotonic()
    time.sleep(1.5)
    check(mgr.proc.poll() is None and len(mgr.pings(t_after)) >= 2,
          "the old configuration keeps running (pings continue)")
    later = [m["STATUS"] for t, m in mgr.snapshot()
             if t > t_after and "STATUS" in m and "READY" not in m]
    check(bool(later) and all("last reload refused" in s for s in later),
          "the periodic STATUS= updates keep saying the last reload was refused", str(later[-2:]))

    write_config(cfg, period=0.25)
    rel, ready2 = reload_cycle(mgr, "valid new file")
    check("<6>reloaded " in mgr.stderr(), "the valid file is taken (log line at priority 6)")
    time.sleep(2.0)

    t_term = time.monotonic()
    mgr.proc.send_signal(signal.SIGTERM)
    stop = mgr.wait_for("STOPPING", "1", after=t_term, timeout=15)
    rc = mgr.finish()
    check(stop is not None, "STOPPING=1 on SIGTERM")
    check(rc == 0, f"exit 0 after SIGTERM (got {rc})")
    all_pings = mgr.pings(ready[0], t_term)
    gap = max_gap(all_pings)
    check(gap <= wd / 2e6, f"pings at most half the interval apart over the whole run, reloads "
          f"included: max gap {gap:.3f} s of {wd / 2e6:.1f} s ({len(all_pings)} pings)")
    err = mgr.stderr()
    check(err.startswith("<"), "under journald every line starts with a <N> priority", err[:200])
    check(all(line[:1] == "<" for line in err.splitlines() if line and not line[0].isspace()),
          "no line without a priority prefix")

    # 2. A stalled frame loop: pings must stop (systemd would then kill and restart it).
    write_config(cfg)
    wd = 1_000_000
    mgr = Manager(tmp, "stall", cfg, watchdog_usec=wd, args=["--test-stall-after-frames", "15"])
    ready = mgr.wait_for("READY", "1")
    check(ready is not None, "stall run: READY=1")
    deadline = time.monotonic() + 30
    while "stalls now" not in mgr.stderr() and time.monotonic() < deadline:
        time.sleep(0.1)
    t_stall = time.monotonic()
    check("stalls now" in mgr.stderr(), "stall run: the loop stalls after 15 frames")
    before = mgr.pings(0, t_stall)
    time.sleep(3 * wd / 1e6)
    after = mgr.pings(t_stall + 0.2)
    check(len(before) >= 1, f"stall run: pings before the stall ({len(before)})")
    check(len(after) == 0, f"stall run: no ping in the {3 * wd / 1e6:.0f} s after the stall "
          f"({len(after)} came)")
    mgr.proc.send_signal(signal.SIGTERM)
    check(mgr.wait_for("STOPPING", "1", after=t_stall) is not None, "stall run: STOPPING=1")
    rc = mgr.finish()
    check(rc == 0, f"stall run: exit 0 after SIGTERM (got {rc})")

    # 3. Bad configurations: exit 78 (EX_CONFIG, the unit's RestartPreventExitStatus=), no READY.
    bad = {
        "unknown key": dict(extra="colour = \"red\""),
        "square size 0": dict(target="square_size_m = 0"),
        "sched_priority out of range": dict(extra="sched_priority = 100"),
        "cpu_affinity not a list": dict(extra="cpu_affinity = 3"),
        "cpu_affinity naming no CPU here": dict(extra="cpu_affinity = [1000]"),
    }
    for name, kw in bad.items():
        path = os.path.join(tmp, "bad.toml")
        write_config(path, **kw)
        mgr = Manager(tmp, "bad" + str(abs(hash(name))), path, watchdog_usec=2_000_000)
        rc = mgr.finish(timeout=30)
        ready = [m for t, m in mgr.snapshot() if m.get("READY") == "1"]
        check(rc == 78 and not ready, f"bad config ({name}): exit 78 without READY (exit {rc})",
              mgr.stderr()[-600:])

    # 4. Real-time settings, when granted (root here; otherwise the refusal must be a warning).
    write_config(cfg, fps=5, extra="cpu_affinity = [0]\nsched_priority = 5\nlock_memory = true")
    mgr = Manager(tmp, "rt", cfg)
    ready = mgr.wait_for("READY", "1")
    check(ready is not None, "real-time run: READY=1", mgr.stderr()[-1000:])
    if ready is not None:
        pid = mgr.proc.pid
        check(os.sched_getaffinity(pid) == {0}, "cpu_affinity [0] applied",
              str(os.sched_getaffinity(pid)))
        with open(f"/proc/{pid}/status") as f:
            vmlck = [l for l in f if l.startswith("VmLck")]
        if os.geteuid() == 0:
            check(os.sched_getscheduler(pid) == os.SCHED_FIFO and
                  os.sched_getparam(pid).sched_priority == 5, "SCHED_FIFO priority 5 applied")
            check(vmlck and int(vmlck[0].split()[1]) > 0, f"memory locked ({vmlck})")
        else:
            err = mgr.stderr()
            check("sched_priority 5 not applied" in err and "LimitRTPRIO" in err,
                  "not root: the refused priority is a warning naming LimitRTPRIO=")
    mgr.proc.send_signal(signal.SIGTERM)
    rc = mgr.finish()
    check(rc == 0, f"real-time run: exit 0 (got {rc})")


if __name__ == "__main__":
    try:
        main()
    finally:
        print(f"{passed} passed, {failed} failed")
    sys.exit(0 if failed == 0 else 1)
