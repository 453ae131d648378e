#!/usr/bin/env bash
# Regression evidence for issues 13 and 14: the tests of NEW (default HEAD) run against the code of
# OLD (default d8a3cd0, main when the issues were filed) and against NEW itself, one row per
# defect / numbered item and test:  item | test | result on OLD | result on NEW.
#
#   scripts/regressions_vs_old.sh [OLD_COMMIT] [NEW_COMMIT]      (TMP=/tmp/reg by default)
#
# Both commits are exported with `git archive` into $TMP/old and $TMP/head (never a worktree, never
# a build folder of the shared tree) and built there (Release, ninja, nice, -j2, the needed targets).
# * CLI tests (tests/app/test_cli.cpp): NEW's uwbsim_tests with SWARMULATOR_BIN / SWARMULATOR_ROOT
#   pointing at OLD's binary and tree (tests/test_util.h reads them).
# * Python and shell tests: NEW's test files with UWBSIM_REPO (and SWARMULATOR_BATCH) set to OLD's
#   tree, so they run OLD's scripts, Makefile and binaries.
# * C++ unit tests (simulator and firmware): NEW's test files compiled against OLD's sources. The
#   firmware tests also use NEW's fakes (tests/firmware/fakes: the platform, not the code under test),
#   or, when those need a firmware type OLD lacks (pairwise factors in SimAgent, from dd99869), the
#   fakes of the commit before that (said above the table).
# * Item 18 needs ANIMATION=ON builds: REG_ANIMATION=1 makes them (else the row says NOT RUN).
#   Names that a fix added and that a test only refers to (a constant, the host power-on hook, the
#   EXTI callback's name) come from $TMP/fw_old/compat_old.h, written below, each only when OLD lacks
#   it; it adds no behaviour. A test that still does not compile (it needs a struct member or a
#   header the fix added) is cut out of its file and reported "FAIL build: <first compiler error>";
#   the rest of the file is built and each test runs in its own process.
# Results: FAIL assert (an assertion failed, first message shown), FAIL build, FAIL absent (the file
# or script the test needs does not exist in OLD), TIMEOUT (600 s), SKIP, PASS.
# ONLY="24" (a list of issue blocks: 13 14 24 24fw) runs those blocks' rows alone, e.g. the issue 24 integrity
# block against its own OLD: ONLY=24 TMP=/tmp/reg24 scripts/regressions_vs_old.sh 5332e24; the firmware
# trees are then built only with REG_FIRMWARE=1. The issue 22 block (firmware that survives first flight,
# OLD 5332e24): ONLY=22 REG_FIRMWARE=1 TMP=/tmp/reg22 scripts/regressions_vs_old.sh 5332e24; REG_STACK=1
# adds its `make firmware-stack` row (builds the cf2 image of both trees against ../shared/fixtures: slow).
# Exit status: 0 when every row is as expected (fails on OLD, or passes there for a guard row; passes
# on NEW) and every item has a test, 1 otherwise (the rows and the untested items say which), 2 on a
# setup error.
set -u
OLD_COMMIT=${1:-d8a3cd0}
NEW_COMMIT=${2:-HEAD}
TMP=${TMP:-/tmp/reg}
[ "$TMP" = /tmp ] && TMP=/tmp/reg  # never the whole of /tmp
REPO=$(git -C "$(dirname "$0")/.." rev-parse --show-toplevel) || exit 2
OLD=$TMP/old
NEW=$TMP/head
FWO=$TMP/fw_old
PY=/usr/bin/python3
[ -x $PY ] || PY=python3
JOBS=${JOBS:-2}
mkdir -p "$TMP"
ONLY=${ONLY:-}
want() { [ -z "$ONLY" ] || [[ " $ONLY " == *" $1 "* ]]; }  # is issue block $1 to run?
FIRMWARE=1
[ -z "$ONLY" ] || [ "${REG_FIRMWARE:-0}" = 1 ] || [[ " $ONLY " == *" 24fw "* ]] || FIRMWARE=0
log() { echo "regressions_vs_old: $*" >&2; }
die() { log "$*"; exit 2; }

# --- 1. the two trees --------------------------------------------------------------------------
export_tree() {  # commit dir: the commit's files in dir; only files whose content changed are
  # rewritten (the build folder, dir/build, is kept, so a later commit rebuilds only what changed)
  local sha
  sha=$(git -C "$REPO" rev-parse --verify "$1^{commit}") || die "$1: not a commit"
  if [ "$(cat "$2/.exported_commit" 2>/dev/null)" != "$sha" ]; then
    rm -rf "$2.export" && mkdir -p "$2.export" "$2" && git -C "$REPO" archive "$sha" | tar -x -C "$2.export" ||
      die "cannot export $1"
    $PY - "$2.export" "$2" <<'EOF' || die "cannot update $2"
import filecmp, os, shutil, sys
src, dst = sys.argv[1:3]
keep = {"build", "regtests", ".exported_commit"}
for root, dirs, files in os.walk(dst, topdown=True):
    rel = os.path.relpath(root, dst)
    if rel == ".":
        dirs[:] = [d for d in dirs if d not in keep]
    for f in files:
        r = os.path.normpath(os.path.join(rel, f))
        if r not in keep and not os.path.lexists(os.path.join(src, r)):
            os.remove(os.path.join(dst, r))
for root, dirs, files in os.walk(src):
    rel = os.path.relpath(root, src)
    os.makedirs(os.path.join(dst, rel), exist_ok=True)
    for f in files:
        s, d = os.path.join(root, f), os.path.join(dst, rel, f)
        if os.path.islink(s) or not os.path.isfile(d) or not filecmp.cmp(s, d, shallow=False):
            if os.path.lexists(d):
                os.remove(d)
            shutil.copy(s, d, follow_symlinks=False)
EOF
    rm -rf "$2.export"
    echo "$sha" >"$2/.exported_commit"
  fi
  echo "$sha"
}
OLD_SHA=$(export_tree "$OLD_COMMIT" "$OLD")
NEW_SHA=$(export_tree "$NEW_COMMIT" "$NEW")
log "OLD $OLD_SHA in $OLD, NEW $NEW_SHA in $NEW"

# OLD's simulator unit tests: NEW's test files built against OLD's uwbsim_core (one guarded line
# appended to OLD's top CMakeLists.txt adds the folder; OLD's sources are untouched).
SIM_TESTS="trajectory/test_trajectory io/test_outputs"
mkdir -p "$OLD/regtests"
for t in $SIM_TESTS; do cp "$NEW/tests/$t.cpp" "$OLD/regtests/$(basename $t).cpp"; done
cat >"$OLD/regtests/CMakeLists.txt" <<'EOF'
# Written by scripts/regressions_vs_old.sh: NEW's test files against this (OLD) tree's uwbsim_core.
find_package(GTest REQUIRED)
file(GLOB regtests ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(f ${regtests})
  get_filename_component(n ${f} NAME_WE)
  add_executable(reg_${n} ${f})
  target_include_directories(reg_${n} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(reg_${n} PRIVATE uwbsim_core GTest::gtest_main)
  target_compile_options(reg_${n} PRIVATE -Wno-error)
  target_compile_definitions(reg_${n} PRIVATE UWBSIM_BINARY="$<TARGET_FILE:swarmulator>" UWBSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()
EOF
grep -q regtests "$OLD/CMakeLists.txt" ||
  printf '\nif(EXISTS ${CMAKE_SOURCE_DIR}/regtests/CMakeLists.txt)\n  add_subdirectory(regtests)  # scripts/regressions_vs_old.sh\nendif()\n' >>"$OLD/CMakeLists.txt"

# --- 2. builds ---------------------------------------------------------------------------------
FW_TARGETS="test_uwb_deck_b test_uwb_deck_b_io2cs test_uwb_deck_b_unpatched test_uwb_deck_b_pins test_uwb_peer_twr
  test_uwb_schedule test_uwb_range_step test_uwb_range_step_f64 test_uwb_twr_frames test_uwb_peer_twr_attacks
  test_uwb_peer_msg test_uwb_auth"
OLD_PW=0  # OLD has the pairwise scheme (issue 11): its tests are built against OLD too
[ -f "$OLD/firmware/src/schemes/uwb_pairwise.c" ] && OLD_PW=1 && FW_TARGETS="$FW_TARGETS test_uwb_swarm_pairwise"
[ "$FIRMWARE" = 1 ] || FW_TARGETS=""
configure() {  # src build
  [ -f "$2/build.ninja" ] || cmake -S "$1" -B "$2" -G Ninja -DCMAKE_BUILD_TYPE=Release >"$2.cfg.log" 2>&1 ||
    die "configure $1 failed: $2.cfg.log"
}
configure "$NEW" "$NEW/build"
log "building NEW (swarmulator, swarmulator-batch, uwbsim_tests, firmware tests)"
nice cmake --build "$NEW/build" -j "$JOBS" --target swarmulator swarmulator-batch uwbsim_tests $FW_TARGETS \
  >"$TMP/new_build.log" 2>&1 || die "NEW does not build: $TMP/new_build.log"
configure "$OLD" "$OLD/build"
log "building OLD (swarmulator, swarmulator-batch)"
nice cmake --build "$OLD/build" -j "$JOBS" --target swarmulator swarmulator-batch >"$TMP/old_build.log" 2>&1 ||
  die "OLD does not build: $TMP/old_build.log"
[ -x "$OLD/build/swarmulator" ] || die "no $OLD/build/swarmulator"

# OLD's firmware with NEW's tests/firmware (tests and fakes): a tree of its own.
FAKES_SHA=$NEW_SHA
if [ "$FIRMWARE" = 1 ]; then
rm -rf "$FWO" && mkdir -p "$FWO/tests" && cp -r "$OLD/firmware" "$FWO/firmware" && cp -r "$NEW/tests/firmware" "$FWO/tests/firmware"
# The fakes are the platform, not the code under test, while they compile against OLD's headers. From
# dd99869 on, SimAgent holds pairwise factors (uwb_pw_link_t, issue 11, after OLD): then the fakes
# come from the commit before the one that put them there (the tests stay NEW's).
FAKES_SHA=$NEW_SHA
if grep -qsw uwb_pw_link_t "$NEW/tests/firmware/fakes/swarm.hpp" && ! grep -rqsw uwb_pw_link_t "$OLD/firmware/include"; then
  x=$(git -C "$REPO" log --reverse --format=%H -S uwb_pw_link_t "$NEW_SHA" -- tests/firmware/fakes/swarm.hpp | head -n 1)
  FAKES_SHA=$(git -C "$REPO" rev-parse "$x^")
  rm -rf "$FWO/tests/firmware/fakes"
  git -C "$REPO" archive "$FAKES_SHA" tests/firmware/fakes | tar -x -C "$FWO" || die "cannot export the fakes of $FAKES_SHA"
  log "fakes from $FAKES_SHA (NEW's need uwb_pw_link_t, which OLD lacks)"
fi
# The authentication of peer frames (issue 24 item 1) came after OLD: its source is left out of the
# libraries (its tests then fail to build on OLD, as they should; the fakes build without it).
[ -f "$FWO/firmware/src/security/uwb_auth.c" ] ||
  sed -i -e 's#[$]{UWB_FW_DIR}/src/security/uwb_auth.c##' "$FWO/tests/firmware/CMakeLists.txt"
# The pairwise scheme (issue 11) came after OLD: its sources and tests are left out.
[ "$OLD_PW" = 1 ] ||
  sed -i -e 's#[$]{UWB_FW_DIR}/src/schemes/uwb_pairwise.c##' -e '/^uwb_fw_test(test_uwb_pairwise/d' -e '/^uwb_fw_test(test_uwb_swarm_pairwise/d' \
    "$FWO/tests/firmware/CMakeLists.txt"
{
  echo "/* Written by scripts/regressions_vs_old.sh: names NEW's tests use that OLD's firmware lacks (values"
  echo " * as in NEW's headers). Only names: no behaviour. */"
  echo "#pragma once"
  lacks() { ! grep -rqw "$1" "$FWO/firmware/include" "$FWO/firmware/src"; }
  lacks UWB_DECK_B_PINOUT_THESIS && {
    echo "#define UWB_DECK_B_PINOUT_THESIS 1  /* the default the issue asks for: tests expect the thesis wiring */"
    echo "#define UWB_DECK_B_PINOUT_IO2_CS 2"
    echo "#ifndef UWB_DECK_B_PINOUT"
    echo "#define UWB_DECK_B_PINOUT UWB_DECK_B_PINOUT_THESIS"
    echo "#endif"; }
  lacks UWB_DECK_B_EXTI_CALLBACK && echo "#define UWB_DECK_B_EXTI_CALLBACK EXTI12_Callback  /* OLD's one IRQ line (IO4) */"
  for kv in "UWB_DECK_B_UNSET 255u" "UWB_DECK_B_IRQ_MAX_LOOPS 8u" "UWB_DECK_B_OK 0" "UWB_DECK_B_SPI_DEAD 2" \
            "UWB_DECK_B_UNCONFIGURED 4" "UWB_SCHEDULE_MIN_RATE_HZ 0.5f" "UWB_STEP_NOT_FINITE 6"; do
    lacks "${kv%% *}" && echo "#define $kv"
  done
  lacks uwbDeckBHostPowerOn && {
    echo "#ifdef __cplusplus"
    echo "extern \"C\" void uwbDeckBHostPowerOn(void);  /* no-op: each test runs in a fresh process */"
    echo "#endif"; }
} >"$FWO/compat_old.h"
echo "void uwbDeckBHostPowerOn(void); void uwbDeckBHostPowerOn(void) {}" >"$FWO/compat_old.c"
grep -qw uwbDeckBHostPowerOn "$FWO/compat_old.h" || : >"$FWO/compat_old.c"
cat >"$FWO/CMakeLists.txt" <<'EOF'
# Written by scripts/regressions_vs_old.sh: OLD's firmware/, NEW's tests/firmware/.
cmake_minimum_required(VERSION 3.18)
project(fw_old_with_new_tests LANGUAGES C CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
set(BUILD_TESTING ON)
add_library(compat_old STATIC compat_old.c)
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-include${CMAKE_SOURCE_DIR}/compat_old.h>)
link_libraries(compat_old)
add_subdirectory(firmware)
EOF
cmake -S "$FWO" -B "$FWO/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >"$FWO/cfg.log" 2>&1 || die "configure $FWO failed: $FWO/cfg.log"
fi  # FIRMWARE

# Builds a target; while it fails to compile, cuts the TEST blocks holding the errors out of its main
# file (recorded in $CUT as binary<TAB>Suite.Test<TAB>first error). A failure outside any TEST
# (includes, fixture, link) fails the whole target: recorded with test "*".
CUT=$TMP/cut.tsv
: >"$CUT"
build_cutting() {  # build_dir target main_cpp
  local i
  for i in 1 2 3 4 5 6; do
    nice ninja -C "$1" -j "$JOBS" "$2" >"$TMP/b_$2.log" 2>&1 && return 0
    $PY - "$3" "$TMP/b_$2.log" "$2" >>"$CUT" <<'EOF' || return 1
import re, sys
src, logf, target = sys.argv[1:4]
text = open(src).read().split("\n")
log = open(logf, errors="replace").read()
name = src.split("/")[-1]
errs = [(int(m.group(1)), m.group(2).strip()) for m in re.finditer(r"%s:(\d+):\d+: error: (.*)" % re.escape(name), log)]
starts = [i for i, l in enumerate(text) if re.match(r"(TEST|TEST_F|TEST_P)\(", l)]
def block(line):  # 0-based [start, end) of the TEST holding a 1-based line, or None
    for s in starts:
        # the test ends at its closing brace, the first line after its start that begins with '}'
        # (its own lines are indented; the namespace's closing lines come after it)
        end = next((i + 1 for i in range(s + 1, len(text)) if text[i].startswith("}")), len(text))
        if s <= line - 1 < end:
            return s, end
    return None
cut = {}
for line, msg in errs:
    b = block(line)
    if b is None:
        print("%s\t*\t%s:%d: %s" % (target, name, line, msg)); sys.exit(1)
    cut.setdefault(b, (line, msg))
if not cut:  # a link error or an error in another file
    m = re.search(r"(undefined reference to [^\n]*|error: [^\n]*)", log)
    print("%s\t*\t%s" % (target, m.group(1) if m else "build failed")); sys.exit(1)
for (s, e), (line, msg) in sorted(cut.items(), reverse=True):
    m = re.match(r"TEST\w*\((\w+),\s*(\w+)\)", text[s])
    print("%s\t%s.%s\t%s:%d: %s" % (target, m.group(1), m.group(2), name, line, msg))
    text[s:e] = ["// cut by scripts/regressions_vs_old.sh: does not compile against OLD"]
open(src, "w").write("\n".join(text))
EOF
  done
  return 1
}
log "building NEW's firmware tests against OLD's firmware in $FWO"
for t in $FW_TARGETS; do
  main=$(sed -n "s/^uwb_fw_test($t .*MAIN \([^ ]*\).*/\1/p" "$FWO/tests/firmware/CMakeLists.txt")
  [ -n "$main" ] || main=$t.cpp
  [ "$t" = test_uwb_range_step_f64 ] && main=test_uwb_range_step.cpp
  build_cutting "$FWO/build" "$t" "$FWO/tests/firmware/$main" || true
done
log "building NEW's simulator unit tests against OLD's uwbsim_core"
cmake -S "$OLD" -B "$OLD/build" >/dev/null 2>&1 || die "reconfigure $OLD failed"
for t in $SIM_TESTS; do
  n=$(basename $t)
  build_cutting "$OLD/build" "reg_$n" "$OLD/regtests/$n.cpp" || true
done

# --- 3. runners: each prints one result ---------------------------------------------------------
squeeze() { tr '\n' ' ' | tr -s ' ' | cut -c1-"${1:-150}"; }
cut_reason() {  # target test -> the recorded build error, if the test (or its whole file) was cut
  awk -F'\t' -v t="$1" -v n="$2" '$1 == t && ($2 == n || $2 == "*") {print $3; exit}' "$CUT"
}
gtest() {  # binary test [env...]: runs one GoogleTest test in its own process from $GT_CWD
  local bin=$1 name=$2 out st
  shift 2
  if [ ! -x "$bin" ] || ! "$bin" --gtest_list_tests --gtest_filter="$name" 2>/dev/null | grep -q '^  '; then
    local why
    why=$(cut_reason "$(basename "$bin")" "$name")
    echo "FAIL build: ${why:-not built}" | squeeze
    return
  fi
  out=$(cd "${GT_CWD:-.}" && env "$@" timeout 600 ${GT_WRAP:-} "$bin" --gtest_filter="$name" 2>&1)
  st=$?
  if [ $st -eq 124 ]; then echo "TIMEOUT"; return; fi
  if grep -q '^\[  SKIPPED \] 1 test' <<<"$out"; then echo "SKIP: $(grep -m1 -A1 'Skipped' <<<"$out" | tail -n1 | squeeze 80)"; return; fi
  if [ $st -eq 0 ] && grep -q '^\[  PASSED  \] 1 test' <<<"$out"; then echo PASS; return; fi
  local first n
  n=$(grep -c ': Failure$' <<<"$out")
  first=$(awk '/: Failure$/ {f=1; sub(/.*\//, ""); printf "%s ", $0; next} f && NF == 0 {exit} f {print}' <<<"$out" | head -n 6 | squeeze 150)
  [ -n "$first" ] || first="exit $st: $(tail -n 3 <<<"$out" | squeeze 100)"
  echo "FAIL assert ($n failed): $first"
}
gtest_x() { GT_WRAP="xvfb-run -a" gtest "$@"; }  # the test binary under its own X server
pytest() {  # dir module.Class.method [env...]: one unittest method from NEW's test folder
  local dir=$1 name=$2 out st
  shift 2
  out=$(cd "$dir" && env "$@" timeout 900 $PY -m unittest "$name" 2>&1)
  st=$?
  if [ $st -eq 124 ]; then echo "TIMEOUT"; return; fi
  if [ $st -eq 0 ]; then
    if grep -q 'skipped' <<<"$out"; then echo "SKIP: $(grep -m1 skipped <<<"$out" | squeeze 80)"; else echo PASS; fi
    return
  fi
  local kind msg
  kind=$(grep -m1 -oE '^(FAIL|ERROR):' <<<"$out" | tr -d :)
  msg=$(awk '/^Traceback/ {t=1} t && /^[A-Za-z_.]*(Error|Exception|Exit)/ {print; exit}' <<<"$out" | squeeze 150)
  case $kind in FAIL) kind="assert" ;; ERROR) kind="error" ;; esac
  echo "FAIL${kind:+ $kind}: ${msg:-exit $st}"
}
shtest() {  # script repo [env...]: a shell test with UWBSIM_REPO=repo; lists the failed checks
  local script=$1 repo=$2 out st
  shift 2
  out=$(env UWBSIM_REPO="$repo" "$@" timeout 900 bash "$script" 2>&1)
  st=$?
  if [ $st -eq 0 ]; then echo PASS; return; fi
  echo "FAIL assert ($(grep -c '^FAIL' <<<"$out") checks): $(grep '^FAIL' <<<"$out" | sed 's/^FAIL: //' | head -n 4 | paste -sd';' | squeeze 150)"
}
absent() {  # path in OLD: FAIL absent, or the following command's result
  if [ ! -e "$OLD/$1" ]; then echo "FAIL absent: $1 does not exist"; return 0; fi
  return 1
}

# A cmake that configures but never builds: OLD's Makefile would build the whole tree for a flag it
# should refuse (test_build_flags.sh only needs to see that it went that far).
SHIM=$TMP/shim
mkdir -p "$SHIM"
printf '#!/bin/sh\n[ "$1" = --build ] && { echo "(regressions_vs_old: cmake --build skipped)"; exit 1; }\nexec %s "$@"\n' "$(command -v cmake)" >"$SHIM/cmake"
chmod +x "$SHIM/cmake"

# --- 4. the rows -------------------------------------------------------------------------------
ROWS=$TMP/rows.tsv
: >"$ROWS"
# A guard row (GUARD=1 row ...) is a test OLD already passed (said why in its item); every other row
# must fail on OLD. Both must pass on NEW.
# After each row both trees get their conf/ and trajectories/ back: OLD's binary overwrites
# conf/parameters.xml when asked to (--log conf/parameters.xml, item 5), and later rows need it.
restore_trees() {
  git -C "$REPO" archive "$OLD_SHA" conf trajectories | tar -x -C "$OLD"
  git -C "$REPO" archive "$NEW_SHA" conf trajectories | tar -x -C "$NEW"
}
row() {
  restore_trees
  printf '%s\t%s\t%s\t%s\t%s\n' "$1" "$2" "$3" "$4" "${GUARD:-0}" >>"$ROWS"
  log "$1 | $2 | old: ${3:0:60} | new: ${4:0:40}"
}

restore_trees
UT=$NEW/build/tests/uwbsim_tests
has() { "$UT" --gtest_list_tests --gtest_filter="$1" 2>/dev/null | grep -q '^  '; }  # a test NEW has
OLDBIN=(SWARMULATOR_BIN="$OLD/build/swarmulator" SWARMULATOR_ROOT="$OLD")
cli() {  # item test
  row "$1" "$2" "$(GT_CWD=$OLD gtest "$UT" "$2" "${OLDBIN[@]}")" "$(GT_CWD=$NEW gtest "$UT" "$2")"
}
simunit() {  # item file test
  row "$1" "$3" "$(GT_CWD=$OLD gtest "$OLD/build/regtests/reg_$2" "$3")" "$(GT_CWD=$NEW gtest "$UT" "$3")"
}
fw() {  # item binary test
  row "$1" "firmware $2: $3" "$(GT_CWD=$FWO gtest "$FWO/build/firmware/tests/$2" "$3")" \
    "$(GT_CWD=$NEW gtest "$NEW/build/firmware/tests/$2" "$3")"
}
py() {  # item folder module.Class.method [env for both...]
  local item=$1 folder=$2 name=$3
  shift 3
  row "$item" "$folder/$name" "$(pytest "$NEW/tests/$folder" "$name" UWBSIM_REPO="$OLD" SWARMULATOR_BATCH="$OLD/build/swarmulator-batch" "$@")" \
    "$(pytest "$NEW/tests/$folder" "$name" UWBSIM_REPO="$NEW" SWARMULATOR_BATCH="$NEW/build/swarmulator-batch" "$@")"
}

if want 14; then
# Issue 14
cli "14.1 disk full" Cli.WriteErrorExitsWithStatus3AndLeavesNothing
cli "14.1 disk full" Cli.DiskFullOnASmallFileSystem
simunit "14.1 disk full" test_outputs Outputs.AWriteThatFailsThrowsAndLeavesNothing
simunit "14.1 disk full" test_outputs Outputs.LogAndResolvedPreferencesReportAFullDevice
cli "14.2 non-finite results" Cli.UnstableGainsExitWithStatus4AndNoSummary
simunit "14.2 non-finite results" test_outputs Summary.GroupNamesAreEscapedAndNonFiniteResultsRefused
py "14.2 non-finite results" batch test_sweep_cli.Integrity.test_diverged_runs_are_rows_with_a_status
simunit "14.3 trajectory files" test_trajectory TrajectoryFile.PhysicallyImpossiblePathsAreRefused
cli "14.4-5 output paths, outputs over inputs" Cli.BadOutputPathsAreFoundBeforeTheRun
simunit "14.4-5 output paths, outputs over inputs" test_outputs Outputs.OutputPathsAreCheckedBeforeTheRun
cli "14.6 --conf DIR" Cli.ConfDirectoryIsBadInput
py "14.6 --conf DIR (swarmulator-batch)" batch test_sweep_cli.Integrity.test_batch_conf_directory_is_bad_input
cli "14.6 group names escaped" Cli.GroupNamesAreEscapedInTheSummary
cli "14.6 TWR budget counted" Cli.TwrExchangesTheBudgetRefusesAreCountedAndReported
cli "14.7 XML/hex floats/one tick (+17 ranges)" Cli.XmlThatWasAcceptedButWrongIsRefused
GUARD=1 fw "14.8 sigma 2e37, float build (guard: the float scheme already refused R = inf; the item is the double build)" test_uwb_range_step UwbRangeStep.NonFiniteMeasurementIsNeverFused
fw "14.8 sigma 2e37 (double)" test_uwb_range_step_f64 UwbRangeStep.NonFiniteMeasurementIsNeverFused
py "14.9 sweep lock" batch test_sweep_cli.Integrity.test_a_second_sweep_on_the_same_table_is_refused
py "14.10 resume/merge validate rows" batch test_sweep_cli.Integrity.test_resume_drops_and_reruns_invalid_rows_and_refuses_duplicates
py "14.11 every input hashed" batch test_sweep_cli.Integrity.test_an_input_file_edited_before_resume_is_another_grid
py "14.12 unwritable output" batch test_sweep_cli.Integrity.test_unwritable_tables_are_clear_errors
py "14.12 --seeds alone" batch test_sweep_cli.Integrity.test_seeds_without_an_axis_run_the_scenario
simunit "14.13 LOG=ON names" test_outputs Outputs.LogOnNamesNeverRepeatWithinASecond
py "14.14 lcm_to_csv gaps" telemetry test_lcm_to_csv.Converter.test_lost_states_are_refused
py "14.14 lcm_to_csv gaps" telemetry test_lcm_to_csv.Converter.test_lost_tail_and_summary_are_refused
row "14.15 make flags" tests/app/test_build_flags.sh \
  "$(shtest "$NEW/tests/app/test_build_flags.sh" "$OLD" PATH="$SHIM:$PATH")" "$(shtest "$NEW/tests/app/test_build_flags.sh" "$NEW")"
# Item 16 and the messages of item 17: rows once their tests are in NEW.
for t in Paths.RunsFromAnyWorkingDirectoryWithTheSameResult Paths.RelativeNamesInAFileAreRelativeToItsFolder; do
  has "$t" && cli "14.16 any working directory" "$t"
done
cli "14.17 messages" Cli.HelpHintAndGroupSizesReadAsEnglish
for t in Messages.ACrossFieldErrorNamesTheLineOrSaysTheValueIsTheDefault Messages.AnLcmUrlThatCannotBeOpenedIsOneLineWithLcmsReason; do
  has "$t" && cli "14.17 messages" "$t"
done
# Item 18 needs an ANIMATION=ON build of each tree (the window stays up for q without the fix);
# REG_ANIMATION=1 builds them ($TMP/{old,head}/build-anim, swarmulator and test_viz_display only).
EXIT_TEST=VizCommandLine.ExitAtEndEndsAWindowRunNobodyWatches
if [ "${REG_ANIMATION:-0}" = 1 ] && command -v xvfb-run >/dev/null; then
  for t in "$OLD" "$NEW"; do
    [ -f "$t/build-anim/build.ninja" ] || cmake -S "$t" -B "$t/build-anim" -G Ninja -DCMAKE_BUILD_TYPE=Release -DANIMATION=ON \
      >"$t/build-anim.cfg.log" 2>&1 || die "configure $t/build-anim failed"
  done
  nice cmake --build "$OLD/build-anim" -j "$JOBS" --target swarmulator >"$TMP/old_anim.log" 2>&1 || die "OLD ANIMATION=ON build failed"
  nice cmake --build "$NEW/build-anim" -j "$JOBS" --target swarmulator test_viz_display >"$TMP/new_anim.log" 2>&1 ||
    die "NEW ANIMATION=ON build failed"
  row "14.18 --exit-at-end (ANIMATION=ON, xvfb-run)" "$EXIT_TEST" \
    "$(GT_CWD=$OLD gtest_x "$NEW/build-anim/tests/viz/test_viz_display" "$EXIT_TEST" SWARMULATOR_BIN="$OLD/build-anim/swarmulator" SWARMULATOR_ROOT="$OLD")" \
    "$(GT_CWD=$NEW gtest_x "$NEW/build-anim/tests/viz/test_viz_display" "$EXIT_TEST")"
else
  o=$(cd "$OLD" && timeout 60 "$OLD/build/swarmulator" --quiet --set duration_s=1 --exit-at-end 2>&1)
  st=$?
  row "14.18 --exit-at-end" "$EXIT_TEST (not run: REG_ANIMATION=1 builds the ANIMATION=ON trees it needs)" \
    "$([ $st -eq 2 ] && echo "FAIL absent: OLD has no --exit-at-end ($(squeeze 90 <<<"$o"))" || echo "OLD took --exit-at-end")" \
    "NOT RUN (needs REG_ANIMATION=1)"
fi
py "14.17 plot_sweep" batch test_plots.Plots.test_bad_table_exits_2
py "14.17 plot_sweep" batch test_plots.Plots.test_one_scheme_one_coverage_and_nearest_slices
py "14.17 plot_sweep" batch test_plots.Plots.test_surface_suptitle_clears_the_panel_titles
fi  # issue 14

if want 13; then
# Issue 13, item 2 (and the fakes of item 3 they run on)
fw "13 pinout (thesis default)" test_uwb_deck_b DeckB.InitUsesThePinoutsPinsAndInterruptLine
fw "13 pinout (IO2-CS option)" test_uwb_deck_b_io2cs DeckB.InitUsesThePinoutsPinsAndInterruptLine
GUARD=1 fw "13 pinout: no-reset-pin option (guard: OLD had this option)" test_uwb_deck_b_pins DeckBNoResetPin.ClaimsAndTouchesOnlyCsAndIrq
fw "13 late TX / HPDWARN" test_uwb_peer_twr UwbPeerTwr.LateFinalAfterASlowEstimateIsCountedAndRecoveredAtOnce
fw "13 late TX / HPDWARN" test_uwb_peer_twr UwbPeerTwr.HpdwarnAfterABusStallIsCaughtAfterStartTransmit
fw "13 late TX / HPDWARN" test_uwb_deck_b_io2cs DeckB.SharedBusAndASlowEstimatorMutex
fw "13 boot silent + persistent" test_uwb_deck_b_io2cs DeckB.BootsSilentUntilConfiguredAndTheConfigurationPersists
fw "13 RX-failed interrupts" test_uwb_deck_b_io2cs DeckB.RxFailedInterruptsAreEnabledSoNoGoodFrameIsDropped
fw "13 SPI speed option (Kconfig 12 MHz)" test_uwb_deck_b_io2cs DeckB.SpiSpeedFollowsTheLocoDeckKconfigChoice
fw "13 IRQ pull-down + bounded loop" test_uwb_deck_b_io2cs DeckB.BrokenOrStuckIrqLineNeverSpinsTheTask
fw "13 SPI self-test + watchdog" test_uwb_deck_b_io2cs DeckB.HealthWatchdogReconfiguresAChipThatLostItsConfiguration
fw "13 minimum rate" test_uwb_schedule UwbSchedule.RateBelowTheMinimumIsRefused
fw "13 minimum rate" test_uwb_peer_twr UwbPeerTwr.RateBelowTheMinimumIsRefused
fw "13 minimum rate" test_uwb_deck_b_io2cs DeckB.RateParamClampedToBudgetAndRefusedBelowTheMinimum
fw "13 poll phase tolerance" test_uwb_peer_twr UwbPeerTwr.TickJitterDoesNotMakeListenersReadoptThePhase
fw "13 poll phase tolerance" test_uwb_twr_frames UwbTwrFrames.PollRoundTripAndRejects
fw "13 redundant dwIdle removed" test_uwb_peer_twr UwbPeerTwr.NoRedundantIdleOnTheExchangePath
fw "13 antenna delay default" test_uwb_deck_b_io2cs DeckB.AntennaDelayDefaultIsUpstreamsLocoDeckValue
CAL=scripts/crazyflie/calibrate_antenna_delay.py
VENV=$REPO/.venv-crazyflie/bin/python
cal_new() {
  [ -x "$VENV" ] || { echo "SKIP: no $VENV (make test's deps step makes it)"; return; }
  PY=$VENV pytest "$NEW/tests/crazyflie" test_ground_tools.Calibration.test_antenna_delay_corrected_and_stored
}
row "13 antenna-delay calibration" "crazyflie/test_ground_tools (calibration)" "$(absent $CAL || echo 'present: not run')" "$(cal_new)"
fw "13 PARAM_ADD + doc comments" test_uwb_deck_b DeckBSource.EveryParamAndLogHasADocCommentAndNoCoreParams
fi  # issue 13

# Issue 24 item 4: the integrity defects found by the attack work (OLD = 5332e24, main when issue 24
# was taken up: ONLY=24 scripts/regressions_vs_old.sh 5332e24). The CLI rows run NEW's tests on OLD's
# binary, the Python rows NEW's tests on OLD's scripts and swarmulator-batch; the transaction's unit
# test needs a class OLD lacks (FAIL build). The tmpfs rows need root (SKIP otherwise).
if want 24; then
cli "24.4a failed run keeps older outputs (--log, .params.xml, --flight-log, --replay --log)" Integrity24.AFailedRunLeavesOlderOutputsAsTheyWere
simunit "24.4a one output transaction (rollback of a failed rename)" test_outputs OutputTransaction.CommitsEveryOutputOrNoneAndKeepsOlderFiles
cli "24.4b inputs never outputs (channel file, --lcm file://, replay inputs, FILE.tmp siblings)" Integrity24.AnOutputIsNeverAnInputOrAnotherOutputsTemporary
cli "24.4c .params.xml with a material containing ':'" Integrity24.SavedPreferencesReadBackWithAnyObstacleMaterial
cli "24.4d central/oracle size limit" Integrity24.JointFiltersRefuseWhatWillNotFit
py "24.4e batch write error: exit 3, path, errno" batch test_sweep_cli.Integrity24.test_batch_write_error_is_exit_3_with_the_path_and_reason
py "24.4e sweep.sh/merge.py write errors: exit 3, no .lock" batch test_sweep_cli.Integrity24.test_sweep_and_merge_write_errors_are_exit_3_and_leave_no_lock
py "24.4e no .lock after a sweep" batch test_sweep_cli.Integrity24.test_a_finished_sweep_leaves_no_lock
py "24.4f non-UTF-8, 131,072+ field, meta list, axes 5" batch test_sweep_cli.Integrity24.test_broken_tables_and_descriptions_are_messages_not_tracebacks
cli "24.4g replay bounds (acc 1e300, init 1e300, dt, t)" Integrity24.ReplayRefusesAbsurdFiniteInputs
cli "24.4h channel law bounds (scale_m 1e200)" Integrity24.ChannelLawsAreBounded
cli "24.4h unique temporaries, stale ones cleaned after kill -9" Integrity24.TemporariesAreUniqueAndStaleOnesCleaned
simunit "24.4h stale temporaries: only dead processes' of this host" test_outputs OutputTransaction.TemporariesAreUniqueAndOnlyDeadProcessesOnesAreRemoved
py "24.4h merge.py --out never replaced silently" batch test_sweep_cli.Integrity24.test_merge_never_replaces_a_table_silently
fi  # issue 24

# Issue 22: firmware that survives first flight (OLD = 5332e24, main when issue 22 was taken up; needs
# REG_FIRMWARE=1 with ONLY and an OLD with the pairwise scheme). NEW's tests and fakes on OLD's firmware;
# the stack row runs NEW's tool on both trees' cf2 images (REG_STACK=1).
if want 22 && [ "$FIRMWARE" = 1 ] && [ "$OLD_PW" = 1 ]; then
fw "22.2 task creation checked" test_uwb_deck_b DeckB.TaskCreationFailureLeavesTheDeckUninitialised
fw "22.3 hand-off drops (full estimator queue)" test_uwb_swarm_pairwise UwbSwarmPairwise.AFullEstimatorQueueNeverDesynchronisesTheFactors
fw "22.4 lost Reports (delayed task, shared bus)" test_uwb_deck_b DeckB.ReportsSurviveADelayedTaskOnASharedBus
fw "22.4 lost Reports (IO2-CS build)" test_uwb_deck_b_io2cs DeckB.ReportsSurviveADelayedTaskOnASharedBus
fw "22.5 incremental virtual anchor" test_uwb_swarm_pairwise UwbSwarmPairwise.MotionBetweenReadAndApplyDoesNotCancelTheCorrection
row "22.7 tdoa_d_m sign (firmware/README.md vs a flight log)" tests/app/test_flight_log_doc.sh \
  "$(shtest "$NEW/tests/app/test_flight_log_doc.sh" "$OLD" SWARMULATOR_BIN="$OLD/build/swarmulator")" \
  "$(shtest "$NEW/tests/app/test_flight_log_doc.sh" "$NEW" SWARMULATOR_BIN="$NEW/build/swarmulator")"
if [ "${REG_STACK:-0}" = 1 ]; then
  stack_row() {  # tree -> PASS, or FAIL with the deck task's line (NEW's tool: OLD has none)
    local out st
    cp "$NEW/firmware/tools/stack_usage.py" "$NEW/firmware/tools/stack_check.sh" "$1/firmware/tools/"
    out=$(cd "$1" && OUT="$1/build/firmware-image" FIXTURE="${FIXTURE:-$REPO/../shared/fixtures/crazyflie-firmware-2a18fc29-min.tar.gz}" \
      timeout 3600 bash firmware/tools/stack_check.sh 2>&1)
    st=$?
    [ $st -eq 0 ] && { echo PASS; return; }
    echo "FAIL assert (exit $st): $(grep -m1 '^task ' <<<"$out" | squeeze 120)"
  }
  row "22.1 deck-B stack (make firmware-stack)" firmware/tools/stack_check.sh "$(stack_row "$OLD")" "$(stack_row "$NEW")"
else
  row "22.1 deck-B stack (make firmware-stack)" "firmware/tools/stack_check.sh (not run: REG_STACK=1 builds both cf2 images)" \
    "$(absent firmware/tools/stack_usage.py || echo 'OLD has the tool: not run')" "NOT RUN (needs REG_STACK=1)"
fi
elif want 22; then
  log "issue 22 rows need REG_FIRMWARE=1 (with ONLY) and an OLD with the pairwise scheme (5332e24)"
fi  # issue 22

# Issue 24 item 1 (firmware): the attack harness of the issue on the fake air and the codec
# (OLD = 5332e24: ONLY=24fw scripts/regressions_vs_old.sh 5332e24). NEW's tests need the key API
# OLD lacks, so they fail to build there (FAIL build); the fakes build against OLD without it.
if want 24fw; then
fw "24.1 forged Final 5 m off, variance 1e-6, 50 frames" test_uwb_peer_twr_attacks UwbPeerTwrAttacks.FiftyForgedPollAndFinalPairsAreAllRefused
fw "24.1 forged frames of an impersonator without the key" test_uwb_peer_twr_attacks UwbPeerTwrAttacks.ForgedFramesFromAnImpersonatorWithoutTheKeyAreAllRefused
fw "24.1 forged sender id among honest peers" test_uwb_peer_twr_attacks UwbPeerTwrAttacks.AForgedSenderIdAmongHonestPeersIsRefusedAndTheSwarmCarriesOn
fw "24.1 1,000 km position, non-PD covariance, variance 1e-12" test_uwb_peer_twr_attacks UwbPeerTwrAttacks.ImplausibleClaimsOfAKeyHolderAreRefused
fw "24.1 sender = destination (Final decoder)" test_uwb_peer_msg UwbPeerMsg.DecodeRejectsNonFiniteBadFieldsAndSelfAddressed
fw "24.1 non-PD / out-of-area plausibility" test_uwb_peer_msg UwbPeerMsg.PlausibilityRefusesWhatNoHonestPeerSends
fw "24.1 one Final replayed 20 times" test_uwb_peer_twr_attacks UwbPeerTwrAttacks.CapturedFramesReplayed20TimesAreAllRefused
fw "24.1 a Final replayed into a live exchange" test_uwb_peer_twr_attacks UwbPeerTwrAttacks.AFinalReplayedIntoALiveExchangeIsRefused
fw "24.1 SipHash-2-4 reference vectors" test_uwb_auth UwbAuth.SipHash24MatchesThe64ReferenceVectors
fw "24.1 old wire versions refused and counted" test_uwb_peer_msg UwbPeerMsg.OldVersionsAreRefusedAsSuch
fw "24.1 key provisioned write-only, silent without it" test_uwb_deck_b DeckB.SilentWithoutTheSwarmKeyWhichIsNeverReadableBack
fi  # issue 24 firmware

# --- 5. the table ------------------------------------------------------------------------------
{
  echo "OLD = $OLD_COMMIT ($OLD_SHA), NEW = $NEW_COMMIT ($NEW_SHA); made by: scripts/regressions_vs_old.sh $OLD_COMMIT $NEW_COMMIT"
  [ "$FAKES_SHA" = "$NEW_SHA" ] || echo "(firmware rows on OLD: NEW's tests with the fakes of $FAKES_SHA)"
  echo
  echo "| item | test | on OLD | on NEW |"
  echo "|---|---|---|---|"
  cut -f1-4 "$ROWS" | sed 's/|/\\|/g; s/\t/ | /g; s/^/| /; s/$/ |/' 
}
# Items with no test in NEW at all (looked up in NEW's tests, so the list shrinks as tests land).
untested=()
if want 14 || want 13; then
has Paths.RunsFromAnyWorkingDirectoryWithTheSameResult || untested+=("14.16 (binary from any working directory)")
grep -rqs -- "exit-at-end" "$NEW/tests" || untested+=("14.18 (--exit-at-end / non-interactive display)")
grep -rqs "cload" "$NEW/tests" || untested+=("14.17 (make -C firmware cload without CRAZYFLIE_BASE)")
grep -rqs "listed by --help" "$NEW/tests" || untested+=("14.17 ('(expected see --help)')")
grep -rqs "group of 1 agent" "$NEW/tests" || untested+=("14.17 ('(group of 1 agents)')")
grep -rqs "ctest --test-dir" "$NEW/tests" || untested+=("14.17 (firmware/README.md's ctest line)")
grep -qsw dwIdle "$NEW"/tests/firmware/test_*.cpp || untested+=("13 (redundant dwIdle calls on the critical path)")
fi
echo
if [ ${#untested[@]} -gt 0 ]; then
  echo "No test in NEW for: $(printf '%s; ' "${untested[@]}" | sed 's/; $//')"
fi
bad=$(awk -F'\t' '($3 == "PASS") != ($5 == 1) || $4 != "PASS"' "$ROWS" | wc -l)
echo
echo "rows: $(wc -l <"$ROWS"), guards: $(awk -F'\t' '$5 == 1' "$ROWS" | wc -l); rows not as expected (regression rows: fail on OLD; guards: pass on OLD; all: pass on NEW): $bad"
[ "$bad" -eq 0 ] && [ ${#untested[@]} -eq 0 ]
