#!/usr/bin/env python3
"""scheme=pairwise through the Crazyflie's own filter (issue 21 item 3, docs/crazyflie_estimator.md
"Pairwise on the drone's filter", docs/results.md): estimator=crazyflie (upstream's 9-state Kalman
filter built from the fixture, with the firmware's pairwise link and hand-off, firmware/src/twr/
uwb_pw_link.c) beside estimator=uwbsim (the project's EKF, the same scheme code) on the same seeds,
n agents, limited coverage, 10 Hz ranging, 65 s.

Per n and estimator: median RMSE over seeds with its 95 % BCa bootstrap interval, mean horizontal
NEES with its interval and the chi^2 band of the mean over the runs that finished, the runs that
diverged (exit status 4; counted, never averaged) and the paired median difference crazyflie -
uwbsim of RMSE (scripts/stats/intervals.py).

With --before PATH (a swarmulator built at another commit): estimator=crazyflie through both on the
same seeds, the paired median difference this - before of RMSE with its interval, the median NEES
of each and the runs with NEES above 10.

Usage (repository root): scripts/experiments/crazyflie_pairwise.py [--seeds 30] [--jobs 2]
                         [--agents 2,4,8] [--swarmulator PATH] [--before PATH] [--out FILE.json] [--md FILE.md]
"""
import argparse
import concurrent.futures as cf
import json
import os
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "stats"))
import estimator_rows  # noqa: E402
import intervals  # noqa: E402

ESTIMATORS = ("uwbsim", "crazyflie")


def one(binary, n, est, seed):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "s.json")
        cmd = [binary, str(n), "--engine", "serial", "--quiet", "--seed", str(seed), "--summary", out,
               "--set", f"estimator={est}", "--set", "scheme=pairwise", "--set", "ranging_hz=10",
               "--set", "duration_s=65", "--set", "coverage=limited"]
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode == 4:
            return {"diverged": True}
        if r.returncode != 0:
            raise SystemExit(f"crazyflie_pairwise: {' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()}")
        with open(out) as f:
            s = json.load(f)
        return {"diverged": False, "rmse_m": s["rmse_m"], "nees": s["nees"]}


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--agents", default="2,4,8")
    ap.add_argument("--swarmulator", default=os.path.join(here, "..", "..", "swarmulator"))
    ap.add_argument("--before", default="")
    ap.add_argument("--out", default="")
    ap.add_argument("--md", default="")
    a = ap.parse_args()
    agents = [int(x) for x in a.agents.split(",")]
    jobs = [(a.swarmulator, n, est, seed) for n in agents for est in ESTIMATORS for seed in range(1, a.seeds + 1)]
    if a.before:
        jobs += [(a.before, n, "crazyflie", seed) for n in agents for seed in range(1, a.seeds + 1)]
    res, before = {}, {}
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futs = {ex.submit(one, *j): j for j in jobs}
        for f in cf.as_completed(futs):
            b, n, est, seed = futs[f]
            (before if (a.before and b == a.before) else res)[(n, est, seed)] = f.result()
    rows = []
    lines = ["| n | estimator | median RMSE m [95 % CI] | mean NEES [95 % CI] | chi2 band | diverged | "
             "RMSE crazyflie - uwbsim m [95 % CI] |", "|---|---|---|---|---|---|---|"]
    for n in agents:
        per = {est: [res[(n, est, s)] for s in range(1, a.seeds + 1)] for est in ESTIMATORS}
        both = [s for s in range(a.seeds) if not per["uwbsim"][s]["diverged"] and not per["crazyflie"][s]["diverged"]]
        diff = None
        if len(both) >= 2:
            diff = intervals.paired_difference([per["crazyflie"][s]["rmse_m"] for s in both],
                                               [per["uwbsim"][s]["rmse_m"] for s in both])
        for est in ESTIMATORS:
            row, cells = estimator_rows.estimator_row({"agents": n, "estimator": est}, per[est], a.seeds,
                                                      diff if est == "crazyflie" else None)
            rows.append(row)
            lines.append(f"| {n} | {est} | {cells} |")
    if a.before:
        lines += ["", "| n | crazyflie RMSE this - before m [95 % CI] | median NEES before / this | NEES > 10 before / this |",
                  "|---|---|---|---|"]
        for n in agents:
            ok = [s for s in range(1, a.seeds + 1)
                  if not res[(n, "crazyflie", s)]["diverged"] and not before[(n, "crazyflie", s)]["diverged"]]
            if len(ok) < 2:
                continue
            now = [res[(n, "crazyflie", s)] for s in ok]
            old = [before[(n, "crazyflie", s)] for s in ok]
            d = intervals.paired_difference([r["rmse_m"] for r in now], [r["rmse_m"] for r in old])
            rows.append({"agents": n, "estimator": "crazyflie", "vs_before_rmse_diff": [d.value, d.low, d.high],
                         "paired_runs": len(ok)})
            lines.append(f"| {n} | {d.fmt(3)} | {statistics.median(r['nees'] for r in old):.2f} / "
                         f"{statistics.median(r['nees'] for r in now):.2f} | {sum(r['nees'] > 10 for r in old)} / "
                         f"{sum(r['nees'] > 10 for r in now)} of {len(ok)} |")
    estimator_rows.write_outputs(a.seeds, rows, "\n".join(lines), a.out, a.md)


if __name__ == "__main__":
    main()
