#!/usr/bin/env bash
# Builds the real Crazyflie 2.1 image (cf2.elf / cf2.bin) with our app, out of
# tree, against the crazyflie-firmware fixture, and checks its size budget.
#
#   firmware/tools/build_image.sh [FIXTURE.tar.gz]
#
# FIXTURE defaults to ../shared/fixtures/crazyflie-firmware-2a18fc29-min.tar.gz
# beside the repository. Everything is written under build/firmware-image/
# (OUT=dir to change): the fixture is extracted afresh and made a git
# repository (upstream's versionTemplate.py asks git for the version), our
# firmware/ files are copied to app/ there (upstream's Kbuild writes objects
# next to the sources, so the working tree stays clean), firmware/patches are
# applied by firmware/Makefile, and upstream's oot.mk builds app/build/cf2.*.
# Exit 0 built and within budget, 1 build or budget failure, 2 bad set-up.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
fixture=${1:-${FIXTURE:-$repo/../shared/fixtures/crazyflie-firmware-2a18fc29-min.tar.gz}}
out=${OUT:-$repo/build/firmware-image}
jobs=${JOBS:-$(nproc 2>/dev/null || echo 2)}

# Budgets (bytes), also in firmware/README.md. Measured at the commit that set
# them: flash 315,904, RAM 94,360, app flash 8,470+41, app RAM 1,136. Raised
# for the pairwise scheme on the drone (uwbB.scheme 4), which links the shared
# pairwise code and the v2 frames (~10.4 KB flash) and keeps its factors in
# static RAM (292 B per peer x 7 + ~0.8 KB, UWB_PW_MAX_AGENTS = 8): measured
# 328,980 / 97,272 / 20,597 / 4,041 (firmware/README.md, "Pairwise on the drone").
# Raised again for issue 22: deck B's task stack is static (STATIC_MEM_TASK_ALLOC, 2,000 B) instead
# of 1,800 B of upstream's FreeRTOS heap (which is .bss either way: the heap's free space grew by
# 1,800 B), and the pairwise exchange's working storage moved from that stack into static state:
# measured 100,272 / 7,041 (+ 96 B of CCM for the task's control block).
# Raised again for issue 23 (broadcast swarm ranging on deck B, UWB_MAX_AGENTS 16 -> 32): the shared
# uwb_swarm_ranging.c (~3.7 KB) and its engine glue (uwbB.protocol 1) in flash, its table
# (uwb_sr_t, 32 neighbours, 2,520 B) and TDMA's per-peer state for 16 more peers (16 x 32 B) in RAM:
# measured before (main at 40d163b) 331,600 / 100,724 / 23,499 / 7,427, with it 338,412 / 103,820 /
# 29,369 / 10,525 (+5,870 B app flash, +3,098 B RAM); the main stack left is 27,252 B (the deck's
# interrupt path needs 464 B, `make firmware-stack`). Not taken: the table could share storage with
# the pairwise factors (never both in use: pairwise is refused on broadcast), -2,520 B of RAM.
# App flash raised again for issue 21 item 3 (pairwise with the whole filter): deck B's pairwise
# link keeps the snapshot of upstream's filter it read for the exchange in flight (S, R, P: 396 B of
# RAM, within the RAM budgets above; the prior, the row of the half and the next reference are made
# from it) and links the whole filter's prior (J P J^T), the factors' conditioning on the position,
# the reference carried by F and the state-scalar hand-off beside the position-only path unpatched
# trees keep: +2,158 B of app flash and +408 B of app RAM measured on 40d163b's tree (23,499 ->
# 25,657 / 7,427 -> 7,835; image 334,876 / 101,524); with issue 23 too (main at 20d910f + these):
# 340,796 / 104,628 / 31,527 / 10,933.
# App flash raised again (from 32,768) for scheme ci on deck B (uwbB.scheme 5, split covariance
# intersection): uwb_ci_omega and its log helper (544 B), the ci step uwb_range_step_ci (296 B), the
# covariance-scale hand-off (40 B) and the shared fusion tail of TDMA and broadcast: measured on
# db81930's tree 340,856 / 104,740 / 32,469 / 11,045, with ci 342,820 / 104,740 / 33,427 / 11,045
# (+958 B app flash, 0 RAM; the other +1,006 B of image flash are upstream's share: the patch's
# kalmanCoreScaleCovariance and newlib's logf). No saving of that size was found: the CRC tables are not linked, uwb_ci_omega is the
# simulator's code too (its recorded ci results keep their bits), and 689 KB of the chip stay free.
FLASH_BUDGET=${FLASH_BUDGET:-344064}        # 336 KiB of the 1008 KiB upstream gives the app
RAM_BUDGET=${RAM_BUDGET:-106496}            # 104 KiB of 128 KiB: the rest is main stack / ISR headroom
APP_FLASH_BUDGET=${APP_FLASH_BUDGET:-34816} # our code, params, logs, constants, the shared scheme and ranging code
APP_RAM_BUDGET=${APP_RAM_BUDGET:-11264}     # our .data + .bss (engine state, SPI buffers, pairwise factors, broadcast table, deck-B stack)

die() { echo "firmware-image: $*" >&2; exit 2; }
[[ -f $fixture ]] || die "fixture not found: $fixture (expected ../shared/fixtures/ beside the repository, or pass the tarball)"
for tool in arm-none-eabi-gcc arm-none-eabi-size git python3 make tar; do
  command -v "$tool" >/dev/null || die "$tool not found (Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi git python3 make)"
done
case $out in /|"$repo"|"$repo/firmware"*) die "refusing OUT=$out";; esac

start=$(date +%s)
rm -rf "$out"
mkdir -p "$out"
tar xzf "$fixture" -C "$out"
base=$out/cf
[[ -f $base/tools/make/oot.mk ]] || die "$fixture: no cf/tools/make/oot.mk inside (not the crazyflie-firmware fixture?)"
# The fixture ships with firmware/patches already applied (its
# estimator_kalman.c has estimatorKalmanGetPositionCovXY): reverse them to
# upstream's text first, so the build below proves that the patches apply.
for p in "$repo"/firmware/patches/*.patch; do
  if (cd "$base" && git apply --reverse --check "$p" 2>/dev/null); then
    (cd "$base" && git apply --reverse "$p")
    echo "firmware-image: fixture had $(basename "$p") applied: reversed to upstream's text"
  fi
done
git -C "$base" init -q
git -C "$base" add -A
git -C "$base" -c user.name=fixture -c user.email=fixture@localhost commit -qm fixture

app=$out/app
mkdir -p "$app"
cp -r "$repo/firmware/Makefile" "$repo/firmware/Kbuild" "$repo/firmware/app-config" \
      "$repo/firmware/include" "$repo/firmware/src" "$repo/firmware/patches" "$app/"
find "$app/src" -name '*.o' -delete

echo "firmware-image: building cf2 against $(basename "$fixture") in $out (make -j$jobs)"
if ! nice make -C "$app" CRAZYFLIE_BASE="$base" -j"$jobs" >"$out/build.log" 2>&1; then
  tail -40 "$out/build.log" >&2
  echo "firmware-image: build FAILED (full log: $out/build.log)" >&2
  exit 1
fi
grep -E '^(patch |Flash|RAM|CCM)' "$out/build.log" || true
elf=$app/build/cf2.elf
[[ -f $elf && -f $app/build/cf2.bin && -f $app/build/cf2.map ]] || { echo "firmware-image: cf2.elf/bin/map missing" >&2; exit 1; }
# Our driver must be in the image, not merely compiled (DECK_DRIVER keeps a pointer in .deckDriver.*).
arm-none-eabi-nm "$elf" >"$out/cf2.nm"
grep -q ' driver_uwbDeckB$' "$out/cf2.nm" || { echo "firmware-image: deck driver uwbDeckB not linked into $elf" >&2; exit 1; }
python3 "$repo/firmware/tools/image_size.py" "$elf" "$app/build/cf2.map" "$app/built-in.o" \
  --flash-budget "$FLASH_BUDGET" --ram-budget "$RAM_BUDGET" \
  --app-flash-budget "$APP_FLASH_BUDGET" --app-ram-budget "$APP_RAM_BUDGET"
echo "firmware-image: $app/build/cf2.bin ($(stat -c %s "$app/build/cf2.bin") B) in $(( $(date +%s) - start )) s"
