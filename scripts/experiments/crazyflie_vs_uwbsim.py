#!/usr/bin/env python3
"""Every scheme through the Crazyflie's own filter (issue 21 item 3, docs/results.md "The drone's own
filter"): estimator=crazyflie (upstream's 9-state Kalman filter built from the fixture) beside
estimator=uwbsim (the project's EKF) on the same seeds, for n agents x scheme (simple, cu, cicu; --schemes
adds ci, deck B's scheme 5) x
world (full coverage; limited coverage without and with the Flowdeck), 65 s, 10 Hz ranging.

Per configuration and estimator: median RMSE over seeds with its 95 % BCa bootstrap interval, mean
horizontal NEES with its interval and the chi^2 band of the mean over the runs that finished, the
runs that diverged (exit status 4: a state or covariance that is not finite or not positive
definite; counted, never averaged), and the paired median difference crazyflie - uwbsim of RMSE over
the seeds where both finished, with its interval (scripts/stats/intervals.py).

Usage (repository root): scripts/experiments/crazyflie_vs_uwbsim.py [--seeds 30] [--jobs 2]
                         [--agents 1,4,8] [--schemes simple,cu,cicu] [--swarmulator PATH]
                         [--out FILE.json] [--md FILE.md]
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "stats"))
import estimator_rows  # noqa: E402
import intervals  # noqa: E402

WORLDS = {
    "full": ["--set", "coverage=full"],
    "limited": ["--set", "coverage=limited"],
    "limited+flow": ["--set", "coverage=limited", "--set", "flow=on"],
}


def one(binary, n, scheme, world, est, seed):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "s.json")
        cmd = [binary, str(n), "--engine", "serial", "--quiet", "--seed", str(seed), "--summary", out,
               "--set", f"estimator={est}", "--set", f"scheme={scheme}", "--set", "ranging_hz=10",
               "--set", "duration_s=65"] + WORLDS[world]
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode == 4:
            return {"diverged": True}
        if r.returncode != 0:
            raise SystemExit(f"crazyflie_vs_uwbsim: {' '.join(cmd)}: exit {r.returncode}: {r.stderr.strip()}")
        with open(out) as f:
            s = json.load(f)
        return {"diverged": False, "rmse_m": s["rmse_m"], "nees": s["nees"], "rejected": s["rejected_updates"]}


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--agents", default="1,4,8")
    ap.add_argument("--schemes", default="simple,cu,cicu", help="schemes for n > 1 (n = 1 runs simple only)")
    ap.add_argument("--swarmulator", default=os.path.join(here, "..", "..", "swarmulator"))
    ap.add_argument("--out", default="")
    ap.add_argument("--md", default="")
    a = ap.parse_args()
    agents = [int(x) for x in a.agents.split(",")]
    configs = []
    for n in agents:
        for scheme in (["simple"] if n == 1 else a.schemes.split(",")):
            for world in WORLDS:
                configs.append((n, scheme, world))
    jobs = [(c, est, seed) for c in configs for est in ("uwbsim", "crazyflie") for seed in range(1, a.seeds + 1)]
    res = {}
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futs = {ex.submit(one, a.swarmulator, c[0], c[1], c[2], est, seed): (c, est, seed) for c, est, seed in jobs}
        for f in cf.as_completed(futs):
            res[futs[f]] = f.result()
    rows = []
    lines = ["| n | scheme | world | estimator | median RMSE m [95 % CI] | mean NEES [95 % CI] | chi2 band | diverged | "
             "RMSE crazyflie - uwbsim m [95 % CI] |", "|---|---|---|---|---|---|---|---|---|"]
    for c in configs:
        n, scheme, world = c
        per = {}
        for est in ("uwbsim", "crazyflie"):
            runs = [res[(c, est, s)] for s in range(1, a.seeds + 1)]
            per[est] = runs
        both = [s for s in range(a.seeds) if not per["uwbsim"][s]["diverged"] and not per["crazyflie"][s]["diverged"]]
        diff = None
        if len(both) >= 2:
            diff = intervals.paired_difference([per["crazyflie"][s]["rmse_m"] for s in both],
                                               [per["uwbsim"][s]["rmse_m"] for s in both])
        for est in ("uwbsim", "crazyflie"):
            row, cells = estimator_rows.estimator_row(
                {"agents": n, "scheme": scheme, "world": world, "estimator": est}, per[est], a.seeds,
                diff if est == "crazyflie" else None)
            rows.append(row)
            lines.append(f"| {n} | {scheme} | {world} | {est} | {cells} |")
    estimator_rows.write_outputs(a.seeds, rows, "\n".join(lines), a.out, a.md)


if __name__ == "__main__":
    main()
