#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Simulated hosts on this machine: one master and N edge hosts, each its own network namespace,
# joined by veth pairs on a bridge inside a private parent namespace (the host's own interfaces
# and addresses are never touched; nothing leaves the machine). LCM's UDP multicast (ttl >= 1)
# crosses the bridge between them as it would a switch.
#
#   tools/netns-cell.sh [--edges N] [--netem HOST=ARGS]... COMMAND [ARG...]
#       stands the cell up and runs COMMAND in the parent namespace with
#         CELL_DIR    a folder with HOST.pid per host (HOST: master, edge0 .. edge{N-1})
#         CELL_HOSTS  the host names, space-separated
#         CELL_EXEC   "tools/netns-cell.sh --exec": $CELL_EXEC HOST CMD... runs CMD on HOST
#         CELL_NETEM  1 if every --netem was applied, 0 if the kernel has no netem (see below)
#       then takes it down (every host namespace ends with the command).
#   tools/netns-cell.sh --exec HOST COMMAND [ARG...]   runs COMMAND in HOST's namespace.
#
# Addresses: 10.77.0.1/24 the master, 10.77.0.(10 + i) edge i, on each host's eth0, with a
# route for 224.0.0.0/4 on eth0 (loopback is up too). --netem edge1='delay 5ms 1ms loss 2%'
# puts a tc netem qdisc on that host's eth0 (egress: what it sends); when the kernel has no
# sch_netem the command still runs, with CELL_NETEM=0 and a message saying so. Needs root, or
# unprivileged user namespaces.
set -euo pipefail
self=$(cd "$(dirname "$0")" && pwd)/$(basename "$0")

if [ "${1:-}" = --exec ]; then
  host=${2:?usage: $0 --exec HOST COMMAND...}
  shift 2
  exec nsenter -t "$(cat "${CELL_DIR:?CELL_DIR is not set: run inside netns-cell.sh}/$host.pid")" -n -- "$@"
fi

edges=3
netem=()
while [ $# -gt 0 ]; do
  case "$1" in
    --edges) edges=$2; shift 2 ;;
    --netem) netem+=("$2"); shift 2 ;;
    --) shift; break ;;
    -*) echo "$0: unknown option $1" >&2; exit 64 ;;
    *) break ;;
  esac
done
if [ $# -eq 0 ]; then
  echo "usage: $0 [--edges N] [--netem HOST=ARGS]... COMMAND [ARG...]" >&2
  exit 64
fi
case "$edges" in '' | *[!0-9]*) echo "$0: --edges must be a number" >&2; exit 64 ;; esac

# Always a fresh parent namespace of our own, whatever namespace this was started in.
if [ "${EDGETRACK_CELL_PARENT:-}" != 1 ]; then
  unshare_args=(-n)
  [ "$(id -u)" -eq 0 ] || unshare_args=(-r -n)
  args=(--edges "$edges")
  for n in "${netem[@]}"; do args+=(--netem "$n"); done
  exec unshare "${unshare_args[@]}" env EDGETRACK_CELL_PARENT=1 bash "$self" "${args[@]}" "$@"
fi

CELL_DIR=$(mktemp -d "${TMPDIR:-/tmp}/edgetrack-cell.XXXXXX")
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$CELL_DIR"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

ip link set lo up
ip link add cellbr type bridge
# No IGMP snooping: with no querier on the bridge every port gets every group, as on a plain
# switch; the subscribers filter by group themselves.
ip link set cellbr type bridge mcast_snooping 0
ip link set cellbr up

hosts=(master)
for ((i = 0; i < edges; i++)); do hosts+=("edge$i"); done
index=0
for host in "${hosts[@]}"; do
  # A host is a process holding a network namespace of its own; commands join it by its pid.
  unshare -n sleep infinity &
  pid=$!
  pids+=("$pid")
  # Wait until the child has its own namespace (unshare has run).
  for _ in $(seq 100); do
    [ "$(readlink "/proc/$pid/ns/net")" != "$(readlink /proc/self/ns/net)" ] && break
    sleep 0.01
  done
  echo "$pid" >"$CELL_DIR/$host.pid"
  if [ "$host" = master ]; then addr=10.77.0.1; else addr=10.77.0.$((10 + index - 1)); fi
  ip link add "veth$index" type veth peer name eth0 netns "$pid"
  ip link set "veth$index" master cellbr up
  nsenter -t "$pid" -n sh -c "
    ip link set lo up
    ip addr add $addr/24 dev eth0
    ip link set eth0 up
    ip link set eth0 multicast on
    ip route add 224.0.0.0/4 dev eth0"
  index=$((index + 1))
done

CELL_NETEM=1
for spec in "${netem[@]}"; do
  host=${spec%%=*}
  qdisc=${spec#*=}
  if [ ! -e "$CELL_DIR/$host.pid" ]; then
    echo "$0: --netem $spec: no host $host (hosts: ${hosts[*]})" >&2
    exit 64
  fi
  # shellcheck disable=SC2086  # the netem arguments are words on purpose
  if ! err=$(nsenter -t "$(cat "$CELL_DIR/$host.pid")" -n tc qdisc add dev eth0 root netem $qdisc 2>&1); then
    echo "netns-cell: netem on $host is not available here ($err): running without it" >&2
    CELL_NETEM=0
  fi
done

export CELL_DIR CELL_NETEM
export CELL_HOSTS="${hosts[*]}"
export CELL_EXEC="bash $self --exec"
"$@"
