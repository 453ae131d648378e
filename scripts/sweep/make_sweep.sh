#!/usr/bin/env bash
# `make sweep`: the reduced grid scripts/sweep/grids/small.grid (108 runs of 65 s),
# into BUILD_DIR/sweep/small.csv, started afresh each time.
#   scripts/sweep/make_sweep.sh BUILD_DIR
set -euo pipefail
build=${1:?usage: $0 BUILD_DIR}
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$repo"
export SWARMULATOR_BATCH=${SWARMULATOR_BATCH:-$build/swarmulator-batch}
mkdir -p "$build/sweep"
out=$build/sweep/small.csv
rm -f "$out" "$out.meta.json"
scripts/sweep.sh --grid scripts/sweep/grids/small.grid --out "$out"
if [[ -x /usr/bin/python3 ]]; then py=/usr/bin/python3; else py=python3; fi
"$py" - "$out" <<'PY'
import sys
import pandas as pd
t = pd.read_csv(sys.argv[1])
s = t.groupby(["scheme", "agents", "ranging_hz"])["rmse_m"].median().unstack("ranging_hz")
print(f"\nmedian RMSE [m] over {t.seed.nunique()} seeds, limited coverage ({len(t)} runs, {sys.argv[1]}):")
print(s.round(3).to_string())
PY
