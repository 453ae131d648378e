#!/usr/bin/env bash
# firmware/README.md's flight-log table says how tdoa_d_m is signed; a simulated flight's log
# (swarmulator --flight-log) must agree with it against the truth (issue 22, item 7): with the
# documented d = |p - a_X| - |p - a_Y| the residual d_logged - d_true is the TDOA noise
# (sd ~ ekf_sigma_tdoa), with the other sign it is tens of metres.
#   UWBSIM_REPO=tree [SWARMULATOR_BIN=binary] tests/app/test_flight_log_doc.sh
set -u
repo=${UWBSIM_REPO:?set UWBSIM_REPO}
bin=${SWARMULATOR_BIN:-$repo/build/swarmulator}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -x "$bin" ] || { echo "FAIL: no simulator binary $bin"; exit 1; }
(cd "$tmp" && "$bin" 4 --conf "$repo/conf/parameters.xml" --set duration_s=10 --flight-log f.csv --quiet >run.log 2>&1) ||
  { echo "FAIL: the simulator run failed: $(tail -n 3 "$tmp/run.log")"; exit 1; }
python3 - "$repo/firmware/README.md" "$repo/conf/parameters.xml" "$tmp/f.csv" <<'PY'
import csv, math, re, statistics, sys
readme, prefs, log = sys.argv[1:4]
row = next((l for l in open(readme, encoding="utf-8") if l.startswith("| `tdoa_i`, `tdoa_j`, `tdoa_d_m`")), None)
if row is None:
    print("FAIL: firmware/README.md has no tdoa_i/tdoa_j/tdoa_d_m row"); sys.exit(1)
m = re.search(r"d = ‖p−a_([ij])‖−‖p−a_([ij])‖", row)
if not m or m.group(1) == m.group(2):
    print("FAIL: the tdoa_d_m row states no formula d = ‖p−a_x‖−‖p−a_y‖: %s" % row.strip()); sys.exit(1)
first = m.group(1)
anchors = [tuple(float(v) for v in p.split(",")) for p in
           re.search(r"<anchors>([^<]*)</anchors>", open(prefs).read()).group(1).split(";")]
res = []
for r in csv.DictReader(l for l in open(log) if not l.startswith("#")):
    if not r["tdoa_i"]:
        continue
    i, j, d = int(r["tdoa_i"]), int(r["tdoa_j"]), float(r["tdoa_d_m"])
    x, y = float(r["true_x_m"]), float(r["true_y_m"])
    di = math.hypot(x - anchors[i][0], y - anchors[i][1])
    dj = math.hypot(x - anchors[j][0], y - anchors[j][1])
    res.append(d - ((di - dj) if first == "i" else (dj - di)))
if len(res) < 100:
    print("FAIL: only %d TDOA rows in the flight log" % len(res)); sys.exit(1)
sd = statistics.pstdev(res)
print("README: d = |p - a_%s| - |p - a_%s|; %d TDOA rows, residual mean %.3f m, sd %.3f m"
      % (first, "j" if first == "i" else "i", len(res), statistics.mean(res), sd))
if sd > 1.0:
    print("FAIL: tdoa_d_m as documented does not match the logged values against the truth (residual sd %.1f m)" % sd)
    sys.exit(1)
PY
