#!/usr/bin/env bash
# Issue 3 acceptance table: n = 1, 2, 4, 8 at RATE Hz (default 10), full and
# limited coverage, SEEDS seeds (default 30), every scheme; median RMSE and
# mean NEES. Uses the sweep tool, so the runs land in results/schemes_<RATE>hz.csv.
#   scripts/experiments/schemes_table.sh [RATE] [SEEDS] [extra sweep.sh options]
set -euo pipefail
cd "$(dirname "$0")/../.."
rate=${1:-10}
seeds=${2:-30}
shift $(( $# > 2 ? 2 : $# ))
mkdir -p results
out=results/schemes_${rate}hz.csv
rm -f "$out"
scripts/sweep.sh --axis agents=1,2,4,8 --axis coverage=full,limited --axis scheme=simple,cu,cicu \
  --seeds "$seeds" --set ranging_hz="$rate" --out "$out" --quiet "$@"
/usr/bin/python3 - "$out" <<'PY'
import sys
import pandas as pd
d = pd.read_csv(sys.argv[1])
t = d.groupby(["coverage", "agents", "scheme"]).agg(rmse=("rmse_m", "median"), nees=("nees", "mean")).reset_index()
print("| coverage | n | simple RMSE [m] | CU RMSE [m] | CI-CU RMSE [m] | simple NEES | CU NEES | CI-CU NEES |")
print("|---|---|---|---|---|---|---|---|")
for (cov, n), g in t.groupby(["coverage", "agents"]):
    r = {row.scheme: row for row in g.itertuples()}
    print(f"| {cov} | {n} | " + " | ".join(f"{r[s].rmse:.3f}" for s in ("simple", "cu", "cicu")) + " | "
          + " | ".join(f"{r[s].nees:.2f}" for s in ("simple", "cu", "cicu")) + " |")
PY
