#!/usr/bin/env python3
"""Which persistent error costs what (issue 20): runs a scenario under errors=measured with one
term at a time switched off (or a filter setting changed), S seeds, for the given schemes, and
prints the mean RMSE, mean NEES and the runs that fail (exit status != 0) per case.

    scripts/experiments/errors_ablation.py [--conf conf/cyberzoo.xml] [--seeds 10] [--bin B]
        [--schemes ranging_hz=0,scheme=cu] [--case NAME=key=v,key=v]... [--jobs 2]
"""
import argparse
import concurrent.futures as cf
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from summary_run import sets_args, summary_run  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASES = [
    ("measured", []),
    ("no anchor offsets", ["err_tdoa_anchor_offset_sigma_m=0"]),
    ("no link fields", ["err_link_bias_sigma_m=0"]),
    ("no sep bias", ["err_tdoa_sep_bias_m=0", "err_tdoa_sep_bias_per_m=0"]),
    ("no survey", ["err_anchor_survey_sigma_m=0"]),
    ("no attitude", ["err_attitude_sigma_deg=0"]),
    ("no flow scale", ["err_flow_scale_mean=0", "err_flow_scale_sigma=0"]),
    ("no flow gyro", ["err_flow_gyro_scale=0", "err_flow_gyro_bias_radps=0"]),
    ("no accel bias/walk", ["accel_bias_sigma_mps2=0.01", "accel_bias_walk_mps2_sqrt_s=0"]),
]


def run(binary, conf, seed, sets):
    """(rmse_m, nees), or None for a run that failed or diverged (counted by the caller)."""
    s = summary_run(binary, ["--conf", conf, "--engine", "serial", "--seed", str(seed)] +
                    sets_args(["errors=measured"] + sets), cwd=ROOT, who="errors_ablation.py", on_error=None)
    return None if s is None else (s["rmse_m"], s["nees"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--conf", default="conf/cyberzoo.xml")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--bin", default=os.path.join(ROOT, "swarmulator"))
    ap.add_argument("--schemes", default="ranging_hz=0,scheme=simple,scheme=cu,scheme=cicu")
    ap.add_argument("--case", action="append", default=[], help="NAME=key=v,key=v: an extra case")
    ap.add_argument("--only-extra", action="store_true")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    cases = [] if a.only_extra else list(CASES)
    for c in a.case:
        name, _, rest = c.partition("=")
        cases.append((name, [kv for kv in rest.split(",") if kv]))
    schemes = a.schemes.split(",")
    print("case | " + " | ".join(schemes))
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for name, sets in cases:
            cells = []
            for sch in schemes:
                res = list(ex.map(lambda sd: run(a.bin, a.conf, sd, sets + [sch]), range(1, a.seeds + 1)))
                ok = [r for r in res if r is not None]
                fail = len(res) - len(ok)
                if not ok:
                    cells.append(f"all {fail} failed")
                    continue
                cells.append(f"{statistics.mean(r[0] for r in ok):.3f} m / NEES {statistics.mean(r[1] for r in ok):.1f}"
                             + (f" ({fail} failed)" if fail else ""))
            print(f"{name} | " + " | ".join(cells), flush=True)


if __name__ == "__main__":
    main()
