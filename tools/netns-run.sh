#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs a command inside a private network namespace whose loopback carries LCM's UDP multicast,
# so no test, demo or benchmark ever sends a packet beyond this machine. Needs root (or
# unprivileged user namespaces). Already inside one (EDGETRACK_NETNS=1): runs the command as is.
set -euo pipefail
if [ $# -eq 0 ]; then
  echo "usage: $0 COMMAND [ARG...]" >&2
  exit 64
fi
if [ "${EDGETRACK_NETNS:-}" = 1 ]; then
  exec "$@"
fi
unshare_args=(-n)
[ "$(id -u)" -eq 0 ] || unshare_args=(-r -n)
exec unshare "${unshare_args[@]}" env EDGETRACK_NETNS=1 bash -c '
  set -e
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo
  exec "$@"' netns-run "$@"
