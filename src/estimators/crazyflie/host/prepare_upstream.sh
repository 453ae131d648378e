#!/bin/sh
# Extracts the crazyflie-firmware fixture the way firmware/tools/build_image.sh
# does (fresh, as a git tree, patches reversed if the fixture carries them) and
# applies the image's patches (firmware/patches), for the host build of
# upstream's Kalman filter (src/estimators/crazyflie/CMakeLists.txt).
#   prepare_upstream.sh FIXTURE.tar.gz OUT_DIR STAMP PATCH...
set -eu
fixture=$1 out=$2 stamp=$3
shift 3
[ -f "$fixture" ] || { echo "prepare_upstream: fixture not found: $fixture" >&2; exit 2; }
tmp=$out.tmp
rm -rf "$tmp"
mkdir -p "$tmp"
# -m: extracted files get the build's time, so the build does not see them as older than the fixture.
tar xzmf "$fixture" -C "$tmp"
base=$tmp/cf
[ -f "$base/src/modules/src/kalman_core/kalman_core.c" ] || { echo "prepare_upstream: $fixture: no cf/src/modules/src/kalman_core/kalman_core.c" >&2; exit 2; }
# Its own repository, so that git apply works on it even inside our work tree.
git -C "$base" init -q
for p in "$@"; do
  if git -C "$base" apply --reverse --check "$p" 2>/dev/null; then git -C "$base" apply --reverse "$p"; fi
done
for p in "$@"; do
  git -C "$base" apply "$p" || { echo "prepare_upstream: $(basename "$p") does not apply to $fixture" >&2; exit 1; }
done
rm -rf "$out"
mv "$tmp" "$out"
touch "$stamp"
