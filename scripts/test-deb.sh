#!/usr/bin/env bash
# scripts/test-deb.sh — packs BUILD_DIR into periscope_<version>_<arch>.deb, installs it on this
# machine with apt (which must satisfy its Depends), runs the main job from /usr with no source
# tree, build folder or environment variable to lean on, and removes the package again.
# Usage: scripts/test-deb.sh [BUILD_DIR]   (root, or sudo; CI runs it on a throw-away machine)
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)

rm -f "$build"/periscope_*.deb
(cd "$build" && cpack -G DEB)
deb=$(ls "$build"/periscope_*.deb)
echo "test-deb: $deb"
dpkg-deb --field "$deb" Depends | tee "$build/deb-depends.txt"
grep -q 'libopencv' "$build/deb-depends.txt" || { echo "test-deb: Depends lacks OpenCV" >&2; exit 1; }
dpkg-deb --contents "$deb" > "$build/deb-contents.txt"
grep -E 'usr/bin/periscope$|shaders/distortion.frag$|periscope/periscope.toml$|periscope/libperiscope_media.so$' \
  "$build/deb-contents.txt"
grep -q 'periscope/libperiscope_media.so$' "$build/deb-contents.txt" ||
  { echo "test-deb: the package lacks the media back end (libperiscope_media.so)" >&2; exit 1; }

export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get install -y -q "$deb"
trap '"${as_root[@]}" apt-get remove -y -q periscope >/dev/null' EXIT
[ "$(command -v periscope)" = /usr/bin/periscope ] || { echo "test-deb: periscope is not /usr/bin/periscope" >&2; exit 1; }

# From an empty folder, with a bare environment: nothing but the installed files.
work=$(mktemp -d)
cd "$work"
env -i HOME="$work" PATH=/usr/bin:/bin periscope --version
env -i HOME="$work" PATH=/usr/bin:/bin periscope --set "telemetry.directory=\"$work/run\"" \
  run --headless --seconds 3 --engage
# The installed shader files work as renderer.shader_dir too.
env -i HOME="$work" PATH=/usr/bin:/bin periscope --set "telemetry.directory=\"$work/run2\"" \
  --set 'renderer.shader_dir="/usr/share/periscope/shaders"' run --headless --seconds 1
ls "$work/run" | grep -q . || { echo "test-deb: the run wrote no telemetry" >&2; exit 1; }
# The media back end, loaded on first use from the installed folder: record the synthetic camera
# to FFV1, then copy that recording to PNG files through the file source.
env -i HOME="$work" PATH=/usr/bin:/bin periscope --set 'camera.source="synthetic"' \
  record "$work/rec.mkv" --frames 5
env -i HOME="$work" PATH=/usr/bin:/bin periscope record "$work/copy" --input "$work/rec.mkv"
[ "$(ls "$work/copy" | grep -c '\.png$')" -eq 5 ] ||
  { echo "test-deb: the recording did not play back through the media back end" >&2; exit 1; }
echo "test-deb: installed package ran the main job and its media back end"
cd / && rm -rf "$work"
