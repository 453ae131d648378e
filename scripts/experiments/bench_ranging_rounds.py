#!/usr/bin/python3
"""Issue 23: the ratios of bench_ranging_scale.sh with intervals (docs/ranging.md).

Interleaved rounds: each round runs every binary once on each of three configurations of
bench_ranging_scale.sh (the same command lines, serial engine, 1,024 x DURATION_S agent-seconds):
8 agents all in range (conf/parameters.xml, coverage=full), conf/large.xml at 1,024 agents as shipped
and at twr_range_m=3. Per round and binary: the ratios 1,024 / 8 per agent-second; with two binaries,
the second's cost over the first's per configuration (paired within the round). Prints the mean over
rounds with a 95 % bootstrap interval (10,000 resamples, seed 1): a shared machine moves single runs
by tenths, which one least-of-REPEAT figure does not show.
  scripts/experiments/bench_ranging_rounds.py BINARY[,BINARY] [ROUNDS=10] [DURATION_S=5]
"""
import json
import os
import random
import resource
import subprocess
import sys
import tempfile

CONFS = {"all8": ("conf/parameters.xml", 8, ["coverage=full"]), "shipped1024": ("conf/large.xml", 1024, []),
         "3m1024": ("conf/large.xml", 1024, ["twr_range_m=3"])}


def run_once(b, conf, n, more, dur):
    """CPU seconds (user + sys of the child) of one broadcast run of 1,024 x dur agent-seconds, and its
    summary; bench_ranging_scale.sh runs the same command lines through this."""
    d = 1024 * dur / n
    cmd = [b, "--conf", conf, "--engine", "serial", "--quiet", "--no-window", "--set", f"agents={n}",
           "--set", f"duration_s={d}", "--set", "ranging_protocol=broadcast",
           "--set", "bcast_period_ms=50"]  # one period for all: the derived default would give the 8-agent baseline 20 ms
    for e in more:
        cmd += ["--set", e]
    fd, out = tempfile.mkstemp(suffix=".json")
    os.close(fd)
    try:
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd + ["--summary", out], check=True, capture_output=True)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        with open(out) as f:
            summary = json.load(f)
    finally:
        os.remove(out)
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), summary


def cost(b, conf, n, more, dur):
    """CPU seconds per agent-second of one run."""
    return run_once(b, conf, n, more, dur)[0] / (1024 * dur)


def mean_ci(xs):
    rng = random.Random(1)
    bs = sorted(sum(rng.choice(xs) for _ in xs) / len(xs) for _ in range(10000))
    return sum(xs) / len(xs), bs[249], bs[9749]


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    bins = sys.argv[1].split(",")
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    dur = float(sys.argv[3]) if len(sys.argv) > 3 else 5.0
    if rounds < 2 or dur <= 0:
        sys.exit("bench_ranging_rounds.py: ROUNDS >= 2 and DURATION_S > 0")
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    rows = []
    for k in range(rounds):
        row = {(b, c): cost(b, *CONFS[c], dur) for c in CONFS for b in bins}
        rows.append(row)
        print(f"round {k}: " + " ".join(f"{b}:{c} {v:.6f}" for (b, c), v in row.items()), flush=True)
    for b in bins:
        for c in ("shipped1024", "3m1024"):
            xs = [r[(b, c)] / r[(b, "all8")] for r in rows]
            m, lo, hi = mean_ci(xs)
            print(f"{b}: ratio {c} / all8 per agent-second: mean {m:.2f} [{lo:.2f}, {hi:.2f}]")
    if len(bins) > 1:
        for c in CONFS:
            m, lo, hi = mean_ci([r[(bins[-1], c)] / r[(bins[0], c)] for r in rows])
            print(f"{bins[-1]} / {bins[0]} cost, {c}: mean {m:.3f} [{lo:.3f}, {hi:.3f}]")


if __name__ == "__main__":
    main()
