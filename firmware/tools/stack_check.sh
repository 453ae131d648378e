#!/usr/bin/env bash
# `make firmware-stack`: the worst-case stack of our tasks and interrupt handlers in the cf2 image
# (firmware/tools/stack_usage.py), against the image build of `make firmware-image`.
#
#   firmware/tools/stack_check.sh [FIXTURE.tar.gz]
#
# Reuses build/firmware-image (OUT=dir) when its copy of firmware/ matches the tree (CI runs this
# right after `make firmware-image`), else builds the image first (firmware/tools/build_image.sh).
# Each unit on a path from an entry point is compiled once more with its recorded Kbuild command plus
# -fstack-usage -fcallgraph-info=su into OUT/stack. Exit 0 every margin >= 25 %, 1 a margin below it
# or a path the tool cannot bound (recursion, an unlisted indirect call), 2 bad set-up.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
out=${OUT:-$repo/build/firmware-image}
app=$out/app
fresh=1
if [[ -f $app/build/cf2.elf ]]; then
  for d in src include patches; do
    diff -rq -x '*.o' -x '.*.cmd' -x '*.su' -x '*.ci' "$repo/firmware/$d" "$app/$d" >/dev/null 2>&1 || fresh=0
  done
  for f in Makefile Kbuild app-config; do cmp -s "$repo/firmware/$f" "$app/$f" || fresh=0; done
else
  fresh=0
fi
if [[ $fresh = 0 ]]; then
  echo "firmware-stack: $out does not hold this tree's image: building it (make firmware-image)"
  OUT=$out "$repo/firmware/tools/build_image.sh" "$@"
fi
start=$(date +%s)
rm -rf "$out/stack"
status=0
nice python3 "$repo/firmware/tools/stack_usage.py" "$out" --work "$out/stack" || status=$?
echo "firmware-stack: $(( $(date +%s) - start )) s"
exit $status
