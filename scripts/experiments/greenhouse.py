#!/usr/bin/env python3
"""Greenhouse acceptance table (issue 3): the worker's RMSE with ranging on and
off for each scheme, and the relays' RMSE with and without the worker, over
S seeds. Runs ./swarmulator with --summary and reads the `groups` of the JSON.

    scripts/experiments/greenhouse.py [--seeds 30] [--bin ./swarmulator] [--jobs 2]
"""
import argparse
import concurrent.futures as cf
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from summary_run import sets_args, summary_run  # noqa: E402


def run(binary, seed, sets):
    s = summary_run(binary, ["--conf", "conf/greenhouse.xml", "--engine", "serial", "--seed", str(seed)] +
                    sets_args(sets), who="greenhouse.py")
    return {g["name"]: g for g in s["groups"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--bin", default="./swarmulator")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    a = ap.parse_args()
    cases = [("worker+relays, ranging off", ["ranging_hz=0"])]
    for s in ("simple", "cu", "cicu"):
        cases.append((f"worker+relays, {s}", [f"scheme={s}"]))
    for s in ("simple", "cu", "cicu"):
        cases.append((f"relays alone, {s}", [f"scheme={s}", "agents=3", "groups=relays:0,1,2"]))
    cases.append(("relays alone, ranging off", ["ranging_hz=0", "agents=3", "groups=relays:0,1,2"]))
    print(f"greenhouse scenario (conf/greenhouse.xml), {a.seeds} seeds; median RMSE [m] (mean NEES)")
    print(f"{'case':34s} {'worker':>18s} {'relays':>18s}")
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for name, sets in cases:
            res = list(ex.map(lambda s: run(a.bin, s, sets), range(1, a.seeds + 1)))
            cols = []
            for g in ("worker", "relays"):
                if g in res[0]:
                    med = statistics.median(r[g]["rmse_m"] for r in res)
                    nees = statistics.mean(r[g]["nees"] for r in res)
                    cols.append(f"{med:8.3f} ({nees:7.1f})")
                else:
                    cols.append(f"{'-':>18s}")
            print(f"{name:34s} {cols[0]:>18s} {cols[1]:>18s}")


if __name__ == "__main__":
    main()
