#!/usr/bin/env bash
# Monte-Carlo sweeps (SPEC 8): scripts/sweep.sh --axis key=v1,v2,... [--axis ...] --seeds S --out FILE.csv
#   [--jobs J] [--resume] [--shard K/N] [--grid FILE] [--conf FILE] [--set key=value]
# See docs/sweeps.md, or scripts/sweep.sh --help.
if [[ -x /usr/bin/python3 ]]; then py=/usr/bin/python3; else py=python3; fi
exec "${PYTHON:-$py}" "$(dirname "${BASH_SOURCE[0]}")/sweep/sweep.py" "$@"
