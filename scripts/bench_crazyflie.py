#!/usr/bin/env python3
"""estimator=crazyflie speed (issue 21 acceptance). Not a test: the machines are shared, so it
prints figures and ratios measured in this one invocation, each the best of REPEATS runs.

  scripts/bench_crazyflie.py [--bin BUILD/swarmulator] [--repeats 3] [--big 256]

Figures: 8 agents, 65 s, serial engine, limited coverage, CI-CU at 10 Hz (the default scenario):
real-time factor = simulated s / CPU s of the run (user + sys of the child: "on one core", the
machine's other load does not count) and / wall s; then the cost per agent-second at --big agents
against 8 (target: within 2x), each beside the same run with estimator=uwbsim (the project's EKF).
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile


def run(binary, n, estimator, extra):
    with tempfile.TemporaryDirectory() as d:
        summary = os.path.join(d, "s.json")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        cmd = [binary, str(n), "--engine", "serial", "--quiet", "--summary", summary,
               "--set", f"estimator={estimator}"] + extra
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if r.returncode != 0:
            sys.exit(f"bench_crazyflie: {' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
        with open(summary) as f:
            s = json.load(f)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        return cpu, s["wall_s"], s["sim_time_s"]


def best(binary, n, estimator, extra, repeats):
    runs = [run(binary, n, estimator, extra) for _ in range(repeats)]
    return min(r[0] for r in runs), min(r[1] for r in runs), runs[0][2]


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(here, "..", "swarmulator"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--big", type=int, default=256)
    ap.add_argument("--big-duration", type=float, default=65.0, help="simulated s of the --big runs")
    a = ap.parse_args()
    if not os.access(a.bin, os.X_OK):
        sys.exit(f"bench_crazyflie: no simulator at {a.bin} (build first: make)")
    base = ["--set", "duration_s=65", "--set", "coverage=limited", "--set", "scheme=cicu", "--set", "ranging_hz=10"]
    big = ["--set", f"duration_s={a.big_duration:g}", "--set", "coverage=limited", "--set", "scheme=cicu",
           "--set", "ranging_hz=10"]
    print(f"estimator=crazyflie benchmark, best of {a.repeats}, serial engine, {os.cpu_count()} cores on the machine")
    res = {}
    for est in ("uwbsim", "crazyflie"):
        res[(est, 8)] = best(a.bin, 8, est, base, a.repeats)
        res[(est, a.big)] = best(a.bin, a.big, est, big, a.repeats)
    for est in ("uwbsim", "crazyflie"):
        cpu, wall, sim = res[(est, 8)]
        print(f"{est:>9}, 8 agents, {sim:g} s: {cpu * 1e3:8.1f} ms CPU {sim / cpu:7.0f}x real time (CPU)"
              f"  | {wall * 1e3:8.1f} ms wall {sim / wall:7.0f}x (wall)")
    cf8, cfb = res[("crazyflie", 8)], res[("crazyflie", a.big)]
    ub8, ubb = res[("uwbsim", 8)], res[("uwbsim", a.big)]
    per = lambda r, n: r[0] / (n * r[2])
    print(f"crazyflie 8 agents real-time factor (CPU): {cf8[2] / cf8[0]:.0f}x (target >= 200x)")
    for est, r8, rb in (("uwbsim", ub8, ubb), ("crazyflie", cf8, cfb)):
        print(f"{est:>9}: cost per agent-second {per(r8, 8) * 1e6:7.1f} us at 8, {per(rb, a.big) * 1e6:7.1f} us at {a.big}:"
              f" ratio {per(rb, a.big) / per(r8, 8):.2f} (target <= 2 for crazyflie)")
    print(f"crazyflie / uwbsim CPU at 8 agents: {cf8[0] / ub8[0]:.2f}")


if __name__ == "__main__":
    main()
