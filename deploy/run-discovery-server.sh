#!/usr/bin/env bash
# Starts the Fast DDS discovery server that every process of a multi-host rqf run is a client of
# (deploy/profiles/multihost.xml, or --discovery-server IP:PORT on each process).
#
# Usage: deploy/run-discovery-server.sh [--listen IP] [--port PORT] [--id N] [--xml FILE]
#   --listen IP   the address clients reach the server at (default 0.0.0.0: every interface)
#   --port PORT   its UDP port (default 11811)
#   --id N        the server's id, 0..255 (default 0); clients name it by position in
#                 RQF_DISCOVERY_SERVER / --discovery-server, so the first server is id 0
#   --xml FILE    a Fast DDS profiles file for the server (its default participant profile; the
#                 command line's address and port win). Not for DDS-Security: Fast DDS 2.9 cannot
#                 run a secure discovery server (see deploy/security/make-pki.sh)
# The server runs in the foreground (for systemd or a test) until SIGINT/SIGTERM.
set -euo pipefail

listen="0.0.0.0"
port="11811"
id="0"
xml=""
while [ $# -gt 0 ]; do
  case "$1" in
    --listen) listen="${2:?--listen needs an IP}"; shift 2 ;;
    --port) port="${2:?--port needs a number}"; shift 2 ;;
    --id) id="${2:?--id needs a number}"; shift 2 ;;
    --xml) xml="${2:?--xml needs a file}"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "run-discovery-server: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

if ! [[ "$port" =~ ^[0-9]+$ ]] || [ "$port" -lt 1 ] || [ "$port" -gt 65535 ]; then
  echo "run-discovery-server: --port must be 1..65535, got '$port'" >&2; exit 2
fi
if ! [[ "$id" =~ ^[0-9]+$ ]] || [ "$id" -gt 255 ]; then
  echo "run-discovery-server: --id must be 0..255, got '$id'" >&2; exit 2
fi
# The server binary itself, not the "fastdds discovery" Python wrapper: the wrapper runs it as a child
# and a SIGTERM to the wrapper (systemd stop, a test's cleanup) would leave the server running.
server="$(command -v fast-discovery-server || true)"
if [ -z "$server" ]; then
  echo "run-discovery-server: 'fast-discovery-server' not found (Debian package fastdds-tools; deploy/setup.sh installs it)" >&2
  exit 1
fi
args=(-i "$id" -l "$listen" -p "$port")
if [ -n "$xml" ]; then
  if [ ! -r "$xml" ]; then echo "run-discovery-server: cannot read --xml $xml" >&2; exit 2; fi
  args+=(-x "$xml")
fi
exec "$server" "${args[@]}"
