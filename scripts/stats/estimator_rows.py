"""One row per (case, estimator) of an estimator comparison over seeds, for the scripts that put
two estimators side by side (scripts/experiments/crazyflie_pairwise.py, crazyflie_vs_uwbsim.py):
the runs that finished and diverged, median RMSE and mean NEES with their 95 % intervals, the
chi^2 band of the mean NEES over the finished runs, and a paired RMSE difference where given.
Writing the JSON rows and the markdown table goes through one atomic write each."""
import json
import os
import sys

import intervals

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "sweep"))
from sweeplib import write_text_atomic  # noqa: E402


def estimator_row(row, runs, seeds, diff=None):
    """`row` (the case's keys) completed from `runs` (dicts with "diverged", "rmse_m", "nees"; the
    diverged ones are counted, never averaged) out of `seeds`, and `diff` (an Interval or None).
    Returns the row and its markdown cells: RMSE | NEES | band | diverged/seeds | diff."""
    ok = [r for r in runs if not r["diverged"]]
    row.update(finished=len(ok), diverged=seeds - len(ok))
    rm = ne = band = None
    if len(ok) >= 2:
        rm = intervals.interval([r["rmse_m"] for r in ok], stat="median")
        ne = intervals.interval([r["nees"] for r in ok], stat="mean")
        band = intervals.nees_band(len(ok))
        row.update(rmse=[rm.value, rm.low, rm.high], nees=[ne.value, ne.low, ne.high], band=list(band))
    if diff is not None:
        row["rmse_diff"] = [diff.value, diff.low, diff.high]
    cells = (f"{rm.fmt(3) if rm else '-'} | {ne.fmt(2) if ne else '-'} | "
             f"{f'[{band[0]:.2f}, {band[1]:.2f}]' if band else '-'} | {seeds - len(ok)}/{seeds} | "
             f"{diff.fmt(3) if diff else ''}")
    return row, cells


def write_outputs(seeds, rows, table, out="", md=""):
    """The table printed; the rows to `out` (JSON) and the table to `md`, each where given."""
    print(table)
    if out:
        write_text_atomic(out, json.dumps({"seeds": seeds, "rows": rows}, indent=1))
    if md:
        write_text_atomic(md, table + "\n")
