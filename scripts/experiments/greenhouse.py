#!/usr/bin/env python3
"""Greenhouse table (issue 3; docs/ranging.md, docs/errors.md): the worker's and the relays' RMSE with ranging on
and off for each scheme, and the relays' alone, over S seeds: per case the median RMSE with its 95 % bootstrap
interval over the seeds, the mean NEES, the worst seed's RMSE, the seeds where the worker is lost (over 3 m),
and the runs that ended without a summary (a divergence stopped with exit 4, counted, not dropped silently).
Runs ./swarmulator with --summary and reads the `groups` of the JSON.

    scripts/experiments/greenhouse.py [--seeds 30] [--bin ./swarmulator] [--jobs 2] [--schemes simple,cu,cicu]
                                      [--set KEY=VALUE ...] [--swarm-only LABEL]
"""
import argparse
import concurrent.futures as cf
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "stats"))
import intervals  # noqa: E402
from summary_run import sets_args, summary_run  # noqa: E402


def run(binary, seed, sets):
    s = summary_run(binary, ["--conf", "conf/greenhouse.xml", "--engine", "serial", "--seed", str(seed)] +
                    sets_args(sets), who="greenhouse.py", on_error=None)
    return None if s is None else {g["name"]: g for g in s["groups"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--bin", default="./swarmulator")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--schemes", default="simple,cu,cicu")
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE for every run (e.g. errors=measured)")
    ap.add_argument("--swarm-only", metavar="LABEL",
                    help="only the worker+relays rows of the schemes, no header, LABEL as their first column (one "
                         "table from several invocations, e.g. one per channel setting)")
    a = ap.parse_args()
    schemes = a.schemes.split(",")
    cases = [("worker+relays, ranging off", ["ranging_hz=0"])]
    for s in schemes:
        cases.append((f"worker+relays, {s}", [f"scheme={s}"]))
    for s in schemes:
        cases.append((f"relays alone, {s}", [f"scheme={s}", "agents=3", "groups=relays:0,1,2"]))
    cases.append(("relays alone, ranging off", ["ranging_hz=0", "agents=3", "groups=relays:0,1,2"]))
    if a.swarm_only:
        cases = [(f"{a.swarm_only} | {s}", [f"scheme={s}"]) for s in schemes]
    extra = "".join(f" --set {x}" for x in a.set)
    if not a.swarm_only:
        print(f"greenhouse scenario (conf/greenhouse.xml){extra}, seeds 1..{a.seeds}: median RMSE [m] with its 95 % "
              "interval, mean NEES, the worst seed's RMSE [m], the seeds where the worker is lost (RMSE over 3 m, the crop "
              "rows' spacing); 'no summary': runs stopped as diverged (exit 4)\n")
        print("| case | worker RMSE | worker NEES | worker worst | worker lost | relays RMSE | relays NEES | relays worst | "
              "no summary |")
        print("|---|---|---|---|---|---|---|---|---|")
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for name, sets in cases:
            runs = list(ex.map(lambda s: run(a.bin, s, sets + a.set), range(1, a.seeds + 1)))
            res = [r for r in runs if r is not None]
            cols = []
            for g in ("worker", "relays"):
                if res and g in res[0]:
                    rmse = [r[g]["rmse_m"] for r in res]
                    nees = [r[g]["nees"] for r in res]
                    med = intervals.interval(rmse, stat="median").fmt(3) if len(rmse) > 1 else f"{rmse[0]:.3f}"
                    nees_s = f"{statistics.mean(nees):.1f}" if all(math.isfinite(x) for x in nees) else "n/a"
                    cols += [med, nees_s, f"{max(rmse):.3g}"]
                    if g == "worker":
                        cols.append(str(sum(1 for x in rmse if x > 3.0)))
                else:
                    cols += ["-", "-", "-"] + (["-"] if g == "worker" else [])
            print(f"| {name} | " + " | ".join(cols) + f" | {len(runs) - len(res)} |")


if __name__ == "__main__":
    main()
