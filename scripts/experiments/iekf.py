#!/usr/bin/env python3
"""The joint filter with iterated updates against the EKF (issue 25 item 2; docs/results.md).

Runs (swarmulator-batch, resumable) scheme=central and scheme=cicu with oracle=on, for each n and each
value V of one remedy's preference (--axis, default joint_iterations=1,5: the iterated EKF; or
joint_second_order=off,on), over seeds 1..S with the extra --set options (default twr_range_m=4:
range-limited), and prints as Markdown, per (n, V): the joint filter's mean NEES (central's own, and the
oracle beside CI-CU) with its 95 % bootstrap interval against the chi-square band, its median RMSE with
interval, and the paired difference (same seeds) of the mean NEES and of the mean RMSE between V and
the first value.

Usage (repository root, after `make build`):
  scripts/experiments/iekf.py --out build/iekf/iekf.csv [--seeds 30] [--agents 4,16] [--axis joint_iterations=1,5]
      [--set twr_range_m=4 ...] [--conf conf/parameters.xml] [--batch PATH] [--threads 1] [--report-only]
"""
import argparse
import csv
import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, "scripts", "stats"))
import intervals as I  # noqa: E402

BATCH = os.path.join(REPO, "build", "UWBSIM_controller-quadrotor-cicu-animOFF-logOFF", "swarmulator-batch")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--agents", default="4,16")
    ap.add_argument("--axis", default="joint_iterations=1,5")
    ap.add_argument("--set", action="append", default=None)
    ap.add_argument("--conf", default=os.path.join(REPO, "conf", "parameters.xml"))
    ap.add_argument("--batch", default=BATCH)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--report-only", action="store_true")
    a = ap.parse_args()
    sets = a.set if a.set is not None else ["twr_range_m=4"]
    agents = [int(x) for x in a.agents.split(",")]
    key, vals = a.axis.split("=", 1)
    ks = vals.split(",")
    schemes = ["central", "cicu"]
    if not a.report_only:
        done = set()
        if os.path.exists(a.out):
            with open(a.out, newline="") as f:
                done = {(int(r["agents"]), r["scheme"], r[key], int(r["seed"])) for r in csv.DictReader(f)}
        todo = [(n, sc, k, s) for n in agents for sc in schemes for k in ks for s in range(1, a.seeds + 1)
                if (n, sc, k, s) not in done]
        if todo:
            os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
            jobs = f"agents,scheme,{key},seed\n" + "".join(f"{n},{sc},{k},{s}\n" for n, sc, k, s in todo)
            cmd = [a.batch, "--conf", a.conf, "--jobs", "-", "--out", a.out, "--threads", str(a.threads),
                   "--progress", "off", "--set", "oracle=on"]
            for s in sets:
                cmd += ["--set", s]
            subprocess.run(cmd, input=jobs, text=True, check=True)
    with open(a.out, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok" and int(r["seed"]) <= a.seeds]
    lo, hi = I.nees_band(a.seeds)
    print(f"| n | joint filter | {key} | runs | mean NEES | median RMSE [m] | NEES: − {ks[0]} (mean) | RMSE: − {ks[0]} (mean) [m] |")
    print("|---|---|---|---|---|---|---|---|")
    label = {"central": "central (flies)", "cicu": "oracle beside CI-CU"}
    for n in agents:
        for sc in schemes:
            base = {int(r["seed"]): r for r in rows if int(r["agents"]) == n and r["scheme"] == sc and r[key] == ks[0]}
            for k in ks:
                g = {int(r["seed"]): r for r in rows if int(r["agents"]) == n and r["scheme"] == sc and r[key] == k}
                seeds = sorted(set(g) & set(base))
                if len(seeds) < 2:
                    continue
                nees = [float(g[s]["oracle_nees"]) for s in seeds]
                rmse = [float(g[s]["oracle_rmse_m"]) for s in seeds]
                ni, ri = I.interval(nees, "mean"), I.interval(rmse)
                band = "in" if lo <= ni.value <= hi else "**out**"
                if k == ks[0]:
                    dn = dr = "—"
                else:
                    d1 = I.paired_difference(nees, [float(base[s]["oracle_nees"]) for s in seeds], "mean")
                    d2 = I.paired_difference(rmse, [float(base[s]["oracle_rmse_m"]) for s in seeds], "mean")
                    dn, dr = f"{d1.fmt(2)} {I.ranking_verdict(d1)}", f"{d2.fmt(4)} {I.ranking_verdict(d2)}"
                print(f"| {n} | {label[sc]} | {k} | {len(seeds)} | {ni.fmt(2)} {band} | {ri.fmt(4)} | {dn} | {dr} |")
    print(f"\nχ² band of the mean NEES over {a.seeds} runs: [{lo:.2f}, {hi:.2f}]; extra preferences: {' '.join(sets)}.")


if __name__ == "__main__":
    main()
