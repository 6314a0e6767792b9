#!/usr/bin/env bash
# Tries the README's two commands the way a new user on a bare Debian 12 would: makes a debootstrap root of
# Debian 12 (minbase: no compiler, no cmake, no git), with this machine's Debian apt sources, copies a clone
# of the repository into it, and runs there, as root, command 1 (setup, build, the smoke run) and then
# command 2 (setup, build, the test suite), each read from the README itself. Prints each command's result
# and, for a failure, the last lines of its output: where a fresh machine stops.
#
#   deploy/check-fresh-machine.sh [--root DIR] [--keep] [--only 1|2]
#
# Needs root, debootstrap (installed with apt-get when missing) and the package registry. Too slow for CI
# (on 2 cores: ~3 min debootstrap, ~5 min packages, ~20 min build, the suite's own time). --keep leaves DIR
# for a look (chroot DIR bash); by default DIR is removed at the end.
# Exit code: 0 both commands passed, 1 one failed, 2 usage or setup error.
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
root="" keep=0 only=""
while [ $# -gt 0 ]; do
  case "$1" in
    --root) root=$2; shift 2 ;;
    --keep) keep=1; shift ;;
    --only) only=$2; shift 2 ;;
    -h|--help) sed -n 2,13p "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "check-fresh-machine: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" -eq 0 ] || { echo "check-fresh-machine: needs root (debootstrap, chroot, mounts)" >&2; exit 2; }
[ -n "$root" ] || root=$(mktemp -d /var/tmp/rqf-fresh.XXXXXX)
log_dir="$root.logs"
mkdir -p "$root" "$log_dir"

mounted=()
cleanup() {
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do umount -l "${mounted[$i]}" 2>/dev/null || true; done
  # And what the commands mounted inside the root (the multihost test's network namespaces under run/netns).
  findmnt -rn -o TARGET | grep "^$root/" | sort -r | while read -r target; do umount -l "$target" 2>/dev/null || true; done
  if [ "$keep" -eq 0 ]; then rm -rf "$root"; fi
}
trap cleanup EXIT

if ! command -v debootstrap > /dev/null; then
  apt-get install -y -q debootstrap > "$log_dir/debootstrap-install.log" 2>&1 ||
    { echo "check-fresh-machine: cannot install debootstrap (see $log_dir/debootstrap-install.log)" >&2; exit 2; }
fi

# The machine's Debian mirror (deb822 sources first, then sources.list), so that the root reaches the same
# registry as this machine.
mirror=$(grep -hs '^URIs:' /etc/apt/sources.list.d/*.sources | awk '{print $2}' | grep -m1 '/debian$' || true)
[ -n "$mirror" ] || mirror=$(grep -hs '^deb ' /etc/apt/sources.list | awk '{print $2}' | grep -m1 '/debian/\?$' || true)
[ -n "$mirror" ] || mirror=http://deb.debian.org/debian
step() { echo "check-fresh-machine: $(date +%H:%M:%S) $*"; }

if [ ! -x "$root/bin/bash" ]; then
  step "debootstrap --variant=minbase bookworm $root $mirror"
  debootstrap --variant=minbase bookworm "$root" "$mirror" > "$log_dir/debootstrap.log" 2>&1 ||
    { echo "check-fresh-machine: debootstrap failed:"; tail -20 "$log_dir/debootstrap.log"; exit 2; }
fi
# The machine's apt sources (Debian's only: a fresh machine has nothing else), DNS, and the kernel's file systems.
rm -f "$root/etc/apt/sources.list"
mkdir -p "$root/etc/apt/sources.list.d"
for f in /etc/apt/sources.list.d/*.sources; do
  if [ -f "$f" ] && grep -qs '/debian' "$f"; then cp "$f" "$root/etc/apt/sources.list.d/"; fi
done
if grep -qs '^deb .*/debian' /etc/apt/sources.list; then grep '^deb .*/debian' /etc/apt/sources.list > "$root/etc/apt/sources.list"; fi
cp /etc/resolv.conf "$root/etc/resolv.conf"
for fs in proc sys dev dev/pts dev/shm; do
  mkdir -p "$root/$fs"
  mount --bind "/$fs" "$root/$fs"
  mounted+=("$root/$fs")
done

step "copying a clone of $repo (HEAD $(git -C "$repo" rev-parse --short HEAD)) to /rqf"
rm -rf "$root/rqf"
git clone -q "$repo" "$root/rqf"

# The two commands as the README gives them (the lines after "# 1." and "# 2." in its first code block).
readme_command() {
  awk -v n="$1" '/^```sh/{block=1; next} /^```/{if (block) exit} block && $0 ~ "^# " n "\\." {want=1; next}
                 block && want && $0 !~ /^#/ && NF {print; exit}' "$repo/README.md"
}
status=0
for n in 1 2; do
  [ -z "$only" ] || [ "$only" = "$n" ] || continue
  command=$(readme_command "$n")
  [ -n "$command" ] || { echo "check-fresh-machine: no command $n in README.md's first sh block" >&2; exit 2; }
  step "command $n: $command"
  start=$SECONDS
  if chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
      TERM=dumb LANG=C.UTF-8 /bin/bash -c "cd /rqf && $command" > "$log_dir/command-$n.log" 2>&1; then
    step "command $n: passed in $(( (SECONDS - start) / 60 )) min; its last lines:"
    tail -5 "$log_dir/command-$n.log" | sed 's/^/    /'
  else
    rc=$?
    step "command $n: FAILED with exit code $rc after $(( (SECONDS - start) / 60 )) min; its last lines:"
    grep -n -m5 -E 'CMake Error|error:|Error [0-9]|FAILED|Failed|E: ' "$log_dir/command-$n.log" | sed 's/^/    /' || true
    tail -25 "$log_dir/command-$n.log" | sed 's/^/    /'
    status=1
  fi
done
step "logs in $log_dir"
exit "$status"
