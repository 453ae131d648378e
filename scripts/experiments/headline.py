#!/usr/bin/env python3
"""The headline table with confidence intervals (issue 25 item 5; docs/results.md).

Runs (through optimum.py, resumable, oracle=on) every scheme over >= 200 seeds at the headline point
(limited coverage, 10 Hz, n = 1, 2, 4, 8 by default) and prints, as Markdown:
  * per scheme and n: median swarm RMSE and mean NEES, each with its 95 % bootstrap interval
    (scripts/stats/intervals.py), the oracle and the PCRB beside CI-CU the same way;
  * per n >= 2: every pair of schemes compared on the same seeds — the paired difference of the median
    RMSE with its interval — and the ranking it supports: a scheme is ranked above another only where
    that interval excludes 0 ("~" otherwise);
  * the chi-square band of the mean NEES for that many runs, and which schemes sit in it.

Usage (repository root, after `make build`):
  scripts/experiments/headline.py --out build/headline/headline.csv [--seeds 200] [--agents 1,2,4,8]
      [--rates 10] [--schemes simple,cu,cicu,pairwise,central] [--conf conf/parameters.xml] [--jobs 2]
      [--swarmulator PATH] [--report-only]
"""
import argparse
import csv
import itertools
import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, "scripts", "stats"))
import intervals as I  # noqa: E402

LABEL = {"simple": "simple", "cu": "CU", "cicu": "CI-CU", "pairwise": "pairwise", "central": "central"}


def load(path, conf, coverage):
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["conf"] == conf and r["coverage"] == coverage]
    groups = {}
    for r in rows:
        groups.setdefault((r["scheme"], int(r["agents"]), float(r["ranging_hz"])), {})[int(r["seed"])] = r
    return groups


def column(g, k, seeds):
    return [float(g[s][k]) for s in seeds]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="the runs table (optimum.py's CSV; resumed when it exists)")
    ap.add_argument("--conf", default="conf/parameters.xml")
    ap.add_argument("--schemes", default="simple,cu,cicu,pairwise,central")
    ap.add_argument("--agents", default="1,2,4,8")
    ap.add_argument("--rates", default="10")
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--coverage", default="limited")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--swarmulator", default=os.path.join(REPO, "swarmulator"))
    ap.add_argument("--report-only", action="store_true")
    a = ap.parse_args()
    if a.seeds < 2:
        ap.error("--seeds: need at least 2 runs for an interval")
    schemes, agents = a.schemes.split(","), [int(x) for x in a.agents.split(",")]
    rates = [float(x) for x in a.rates.split(",")]
    if not a.report_only:
        cmd = [sys.executable, os.path.join(REPO, "scripts", "experiments", "optimum.py"), "--out", a.out, "--confs",
               a.conf, "--schemes", a.schemes, "--agents", a.agents, "--rates", a.rates, "--seeds", str(a.seeds),
               "--jobs", str(a.jobs), "--coverage", a.coverage, "--swarmulator", a.swarmulator]
        subprocess.run(cmd, check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    groups = load(a.out, a.conf, a.coverage)
    seeds = list(range(1, a.seeds + 1))
    missing = [(s, n, f) for s in schemes for n in agents for f in rates
               if not all(x in groups.get((s, n, f), {}) for x in seeds)]
    if missing:
        print(f"headline.py: {a.out}: runs missing for {missing[:4]}{' ...' if len(missing) > 4 else ''} "
              f"(expected seeds 1..{a.seeds}); run without --report-only", file=sys.stderr)
        return 2
    band = I.nees_band(a.seeds)
    for f in rates:
        print(f"\n### {a.conf}, {a.coverage} coverage, {f:g} Hz, {a.seeds} seeds\n")
        print(f"Median swarm RMSE [m] with its 95 % bootstrap interval; below it the mean NEES [interval]. "
              f"χ² band of the mean NEES over {a.seeds} runs: [{band[0]:.2f}, {band[1]:.2f}].\n")
        print("| | " + " | ".join(f"n = {n}" for n in agents) + " |")
        print("|---|" + "---|" * len(agents))
        rows = [(LABEL.get(s, s), s, "rmse_m", "nees") for s in schemes]
        if "cicu" in schemes:
            rows += [("oracle beside CI-CU", "cicu", "oracle_rmse_m", "oracle_nees"), ("PCRB beside CI-CU", "cicu", "bound_m", None)]
        for label, s, k, nk in rows:
            cells = []
            for n in agents:
                g = groups[(s, n, f)]
                c = I.interval(column(g, k, seeds)).fmt()
                if nk:
                    c += "<br>" + I.interval(column(g, nk, seeds), "mean").fmt(2)
                cells.append(c)
            print(f"| {label} | " + " | ".join(cells) + " |")
        print("\nPaired comparisons (same seeds): median RMSE of the row's first scheme minus the second's [95 % interval], "
              "and the ranking it supports (`<` below, `>` above, `~` not distinguishable: the interval holds 0).\n")
        pairs = list(itertools.combinations(schemes, 2))
        multi = [n for n in agents if n >= 2]
        print("| pair | " + " | ".join(f"n = {n}" for n in multi) + " |")
        print("|---|" + "---|" * len(multi))
        for s1, s2 in pairs:
            cells = []
            for n in multi:
                d = I.paired_difference(column(groups[(s1, n, f)], "rmse_m", seeds), column(groups[(s2, n, f)], "rmse_m", seeds))
                cells.append(f"{d.fmt()} {I.ranking_verdict(d)}")
            print(f"| {LABEL.get(s1, s1)} − {LABEL.get(s2, s2)} | " + " | ".join(cells) + " |")
        print("\nConsistency (mean NEES interval against the band):")
        for s in schemes:
            ins = []
            for n in agents:
                iv = I.interval(column(groups[(s, n, f)], "nees", seeds), "mean")
                ins.append(f"n = {n} {'in' if band[0] <= iv.value <= band[1] else 'out'}")
            print(f"* {LABEL.get(s, s)}: " + ", ".join(ins))
    return 0


if __name__ == "__main__":
    sys.exit(main())
