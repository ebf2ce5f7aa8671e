#!/usr/bin/env bash
# scripts/fresh-machine-check.sh — proves the README on a machine that never saw the project: a
# clean Debian 12 root (mmdebstrap --variant=minbase bookworm), a clean export of HEAD in it (no
# ../shared beside it, no build, nothing installed by hand), and inside it the README's two set-up
# commands, read from README.md and run exactly as written, one after the other, as root in a
# fresh login environment. Prints each command's wall time, the CTest summary and every skipped
# test with its reason; exits non-zero if either command fails. What it mounted is unmounted and
# the root removed on every exit path (also SIGINT/SIGTERM).
#
# usage: scripts/fresh-machine-check.sh [--keep] [--dir DIR] [--on-disk]
#   --keep     leave the root in place (its path is printed) for a look inside
#   --dir DIR  where the root goes: a new or empty folder, removed at the end (default: a new
#              folder under /var/tmp)
#   --on-disk  build the root on DIR's file system instead of a 12 GB tmpfs mounted there (the
#              root and its build take about 6 GB; freeing them on a disk with discard takes
#              minutes, a tmpfs is gone at once)
# needs: root (mmdebstrap's root mode, chroot, mount), git; installs mmdebstrap if missing.
set -euo pipefail
{ # The whole script is read before it runs: an edit to this file mid-run cannot change the run.
cd "$(dirname "$0")/.."
repo=$PWD

keep=0
on_disk=0
root=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --keep) keep=1 ;;
    --dir) root=$2; shift ;;
    --on-disk) on_disk=1 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "fresh-machine-check: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
[[ $(id -u) -eq 0 ]] || { echo "fresh-machine-check: must run as root (chroot, mount)" >&2; exit 2; }

# The two set-up commands: the ```sh blocks under "## Set-up" in HEAD's README.md (one commit for
# the commands and the export, whatever is committed meanwhile).
head=$(git -C "$repo" rev-parse HEAD)
mapfile -t commands < <(awk '
  /^## / { in_setup = ($0 ~ /^## Set-up/) }
  in_setup && /^```sh$/ { in_block = 1; next }
  in_block && /^```$/ { in_block = 0; next }
  in_block { print }' <(git -C "$repo" show "$head:README.md"))
if [[ ${#commands[@]} -ne 2 ]]; then
  echo "fresh-machine-check: README.md's Set-up section must hold exactly two one-line sh" \
       "blocks; found ${#commands[@]} line(s)" >&2
  exit 2
fi

if ! command -v mmdebstrap >/dev/null; then
  echo "fresh-machine-check: installing mmdebstrap (Debian package)"
  apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends mmdebstrap >/dev/null
fi

# The root is removed at the end, whatever is in it: never a folder that holds something already.
if [[ -n $root && -e $root && -n $(ls -A "$root" 2>/dev/null) ]]; then
  echo "fresh-machine-check: --dir $root is not empty; name a new or empty folder" >&2
  exit 2
fi
[[ -n $root ]] || root=$(mktemp -d /var/tmp/periscope-fresh.XXXXXX)
mkdir -p "$root"
root=$(realpath "$root")
mounted=()
child=""
# The long steps run in the background and the script waits for them, so a signal reaches the
# traps at once instead of after the step.
in_background() {
  "$@" &
  child=$!
  local rc=0
  wait "$child" || rc=$?
  child=""
  return "$rc"
}
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [[ -n $child ]]; then  # mmdebstrap unmounts what it mounted itself when told to stop
    kill -TERM "$child" 2>/dev/null || true
    wait "$child" 2>/dev/null || true
  fi
  # Whatever still runs inside the root (a test's Xvfb or jackd after SIGINT) holds its mounts.
  local pid
  for pid in /proc/[0-9]*; do
    [[ $(readlink "$pid/root" 2>/dev/null) == "$root" ]] && kill -KILL "${pid#/proc/}" 2>/dev/null
  done
  # --keep on a tmpfs: the root's own mount (the first) stays; the ones inside it go.
  local i first=0
  [[ $keep -eq 1 && $on_disk -eq 0 ]] && first=1
  for ((i = ${#mounted[@]} - 1; i >= first; i--)); do
    umount "${mounted[i]}" 2>/dev/null || umount -l "${mounted[i]}" || true
  done
  if [[ $keep -eq 1 ]]; then
    echo "fresh-machine-check: root kept at $root (umount it, or rm -rf it with --on-disk)"
  elif findmnt -rn -o TARGET | grep -qF "$root"; then
    echo "fresh-machine-check: something is still mounted under $root; not removing it" >&2
  else
    rm -rf --one-file-system "$root"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

seconds() { printf '%d min %02d s' $(($1 / 60)) $(($1 % 60)); }

if [[ $on_disk -eq 0 ]]; then
  mount -t tmpfs -o size=12G,mode=0755 fresh-root "$root"
  mounted+=("$root")
fi
start=$SECONDS
echo "fresh-machine-check: a clean Debian 12 root in $root"
in_background mmdebstrap --variant=minbase --quiet bookworm "$root"
echo "fresh-machine-check: root made in $(seconds $((SECONDS - start)))"

# A clean export of HEAD, as a fresh clone has it (committed files only).
mkdir -p "$root/root/periscope"
git -C "$repo" archive --format=tar "$head" | tar -x -C "$root/root/periscope"
echo "fresh-machine-check: HEAD ${head:0:7} exported to /root/periscope"

mount_in() {  # mount_in TARGET MOUNT-ARGS...
  mount "${@:2}" "$root$1"
  mounted+=("$root$1")
}
mount_in /proc -t proc proc
mount_in /dev --bind /dev
mount_in /dev/pts -t devpts devpts
mount_in /dev/shm -t tmpfs -o mode=1777 shm
mount_in /tmp -t tmpfs -o mode=1777 tmp
cp -L /etc/resolv.conf "$root/etc/resolv.conf"
# mmdebstrap writes no /etc/hosts; Debian's installer writes this one on every machine it sets up.
[[ -e $root/etc/hosts ]] || printf '%s\n' '127.0.0.1	localhost' "127.0.1.1	$(hostname)" \
  '::1	localhost ip6-localhost ip6-loopback' 'ff02::1	ip6-allnodes' 'ff02::2	ip6-allrouters' \
  >"$root/etc/hosts"

log=$root/root/fresh-machine-check.log
: >"$log"
failed=0
for i in 0 1; do
  echo
  echo "fresh-machine-check: README command $((i + 1)) of 2:"
  echo "  ${commands[i]}"
  t0=$SECONDS
  rc=0
  in_background chroot "$root" /usr/bin/env -i HOME=/root USER=root LOGNAME=root SHELL=/bin/bash \
    TERM=dumb LANG=C.UTF-8 PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    /bin/bash -c "cd /root/periscope && ${commands[i]}" > >(tee -a "$log") 2>&1 || rc=$?
  echo "fresh-machine-check: README command $((i + 1)) exited $rc after $(seconds $((SECONDS - t0)))"
  walls[i]=$((SECONDS - t0))
  codes[i]=$rc
  [[ $rc -eq 0 ]] || failed=1
done

echo
echo "fresh-machine-check: summary (Debian 12 minbase root, HEAD ${head:0:7}, $(date -u +%F))"
for i in 0 1; do
  echo "  command $((i + 1)): exit ${codes[i]}, $(seconds "${walls[i]}")"
done
grep -E '^[0-9]+% tests passed|^Total Test time' "$log" | sed 's/^/  /' || true
# Skipped tests with the reason each gave: CTest's closing list names them, its LastTest.log holds
# their output (GoogleTest's "file:line: Skipped" line is followed by the message).
last=$root/root/periscope/build/Testing/Temporary/LastTest.log
mapfile -t skipped < <(sed -n 's/^\t *[0-9]* - \(.*\) (Skipped)$/\1/p' "$log" | sort -u)
if [[ ${#skipped[@]} -gt 0 ]]; then
  echo "  skipped (${#skipped[@]}), with the reason each gave:"
  for name in "${skipped[@]}"; do
    reason=$(awk -v n="$name" '
      substr($0, index($0, "Testing: ") + 9) == n && /^[0-9]+\/[0-9]+ Testing: / { inside = 1; next }
      inside && /: Skipped$/ { getline; print; exit }
      inside && /^<end of output>$/ { print prev; exit }
      inside && NF { prev = $0 }' "$last" 2>/dev/null)
    echo "    $name: ${reason:-no reason printed}"
  done
else
  echo "  skipped: none"
fi
if [[ $failed -ne 0 ]]; then
  echo "fresh-machine-check: FAILED (the output above; --keep leaves the root and $log)" >&2
  exit 1
fi
echo "fresh-machine-check: both README commands passed on a fresh Debian 12 root"
exit 0
}
