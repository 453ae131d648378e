#!/usr/bin/env python3
"""The full-information reference against the joint filter (issue 25 items 1 and 2; docs/results.md).

Runs (swarmulator-batch, resumable: rows already in --out are kept) the default scheme with
oracle=on and reference=smoother over seeds 1..S at each n and each TWR range (0 = unlimited,
4 = range-limited), and prints as Markdown, per (n, range):
  * the smoother's and the oracle's mean NEES with 95 % bootstrap intervals (scripts/stats/intervals.py)
    and whether each interval meets the chi-square band of S runs;
  * their median RMSE with intervals, and the paired difference smoother - oracle of the mean RMSE over
    the same seeds (the smoother is at or below the joint filter where that interval lies below 0);
  * the Gauss-Newton passes and any run that did not converge.
Extra --set options go to every run (e.g. --set joint_iterations=5 for the iterated oracle).

Usage (repository root, after `make build`):
  scripts/experiments/smoother.py --out build/smoother/smoother.csv [--seeds 30] [--agents 2,4,8,16]
      [--ranges 0,4] [--set KEY=VALUE ...] [--batch PATH] [--threads 1] [--report-only]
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


def run(a, agents, ranges):
    done = set()
    if os.path.exists(a.out):
        with open(a.out, newline="") as f:
            for r in csv.DictReader(f):
                done.add((int(r["agents"]), float(r["twr_range_m"]), int(r["seed"])))
    # Seed by seed, so that a table cut short has the same seeds at every (n, range) and pairs stay pairs.
    todo = [(n, r, s) for s in range(1, a.seeds + 1) for n in agents for r in ranges if (n, r, s) not in done]
    if not todo:
        return
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    jobs = "agents,twr_range_m,seed\n" + "".join(f"{n},{r:g},{s}\n" for n, r, s in todo)
    cmd = [a.batch, "--jobs", "-", "--out", a.out, "--threads", str(a.threads), "--progress", "off",
           "--set", "oracle=on", "--set", "reference=smoother"]
    for s in a.set:
        cmd += ["--set", s]
    subprocess.run(cmd, input=jobs, text=True, check=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--agents", default="2,4,8,16")
    ap.add_argument("--ranges", default="0,4")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--batch", default=BATCH)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--report-only", action="store_true")
    a = ap.parse_args()
    if a.seeds < 2:
        ap.error("--seeds: need at least 2 runs for an interval")
    agents = [int(x) for x in a.agents.split(",")]
    ranges = [float(x) for x in a.ranges.split(",")]
    if not a.report_only:
        run(a, agents, ranges)
    with open(a.out, newline="") as f:
        rows = list(csv.DictReader(f))
    print("| n | TWR range | runs | smoother NEES | oracle NEES | smoother RMSE [m] | oracle RMSE [m] "
          "| smoother − oracle, mean RMSE [m] | GN passes |")
    print("|---|---|---|---|---|---|---|---|---|")
    counts = set()
    for n in agents:
        for rg in ranges:
            g = [r for r in rows if int(r["agents"]) == n and float(r["twr_range_m"]) == rg and r.get("status", "ok") == "ok"
                 and int(r["seed"]) <= a.seeds]
            if len(g) < 2:
                continue
            g.sort(key=lambda r: int(r["seed"]))
            col = lambda k: [float(r[k]) for r in g]  # noqa: E731
            lo, hi = I.nees_band(len(g))
            inb = lambda iv: "in" if lo <= iv.value <= hi else "**out**"  # the mean NEES against the band (SPEC 6)  # noqa: E731
            sn, on = I.interval(col("smoother_nees"), "mean"), I.interval(col("oracle_nees"), "mean")
            sr, orr = I.interval(col("smoother_rmse_m")), I.interval(col("oracle_rmse_m"))
            d = I.paired_difference(col("smoother_rmse_m"), col("oracle_rmse_m"), "mean")
            passes = col("smoother_iterations")
            bad = [r["seed"] for r in g if r["smoother_converged"] not in ("1", "True")]  # reported, never dropped
            counts.add(len(g))
            print(f"| {n} | {'∞' if rg == 0 else f'{rg:g} m'} | {len(g)} | {sn.fmt(2)} {inb(sn)} | {on.fmt(2)} {inb(on)} "
                  f"| {sr.fmt(4)} | {orr.fmt(4)} | {d.fmt(4)} {I.ranking_verdict(d)} "
                  f"| {min(passes):.0f}–{max(passes):.0f}{f', {len(bad)} not converged (seeds {sorted(bad, key=int)})' if bad else ''} |")
    bands = "; ".join(f"{k} runs [{I.nees_band(k)[0]:.2f}, {I.nees_band(k)[1]:.2f}]" for k in sorted(counts, reverse=True))
    print(f"\nχ² band of the mean NEES: {bands} ('in'/'out': the mean against the band of its run count).")


if __name__ == "__main__":
    main()
