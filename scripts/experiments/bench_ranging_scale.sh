#!/usr/bin/env bash
# Issue 23: cost per agent-second of broadcast swarm ranging at 1,024 agents against 8 agents, in the
# same invocation (docs/ranging.md). conf/large.xml (range-limited: peers within twr_range_m) with
# ranging_protocol=broadcast; baselines: the same file with agents=8 (30 m apart: nobody in range), and
# conf/parameters.xml with 8 agents in full coverage (everyone in range). CPU time (user +
# sys of the child) over agents x simulated seconds; prints both and the ratio. Every run gets the
# same agent-seconds (1,024 x DURATION_S: 8 agents fly 128 x as long, 256 agents 4 x), so start-up
# and parsing weigh the same on both sides (8 agents for 5 s cost 0.02 s of CPU, mostly start-up).
#   scripts/experiments/bench_ranging_scale.sh [BINARY[,BINARY...]] [DURATION_S] [EXTRA --set ...]
# Several binaries (comma-separated, e.g. a baseline build and this one): each configuration runs every
# binary in turn, so a change of the machine's load falls on all of them alike; the ratios are within
# one binary's rows. REPEAT=N runs each N times and keeps the least CPU time (the run least disturbed
# by other work on the machine; default 1).
set -euo pipefail
cd "$(dirname "$0")/../.."
bins=${1:-./swarmulator}
dur=${2:-2}
shift $(( $# > 2 ? 2 : $# )) || true
exec /usr/bin/python3 - "$bins" "$dur" "${REPEAT:-1}" "$@" <<'PY'
import sys
sys.path.insert(0, "scripts/experiments")
from bench_ranging_rounds import run_once  # noqa: E402  the same command line and CPU count
bins, dur, repeat, extra = sys.argv[1].split(","), float(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
if repeat < 1:
    sys.exit("bench_ranging_scale.sh: REPEAT must be >= 1")

def cost(b, conf, n, more):
    """Least CPU seconds over `repeat` runs of 1,024 x dur agent-seconds, and the last run's summary."""
    best = None
    for _ in range(repeat):
        cpu, j = run_once(b, conf, n, more + extra, dur)
        best = cpu if best is None else min(best, cpu)
    return best, best / (1024 * dur), j

runs = [("conf/large.xml", 8, [], "a"), ("conf/parameters.xml", 8, ["coverage=full"], "c"),
        ("conf/large.xml", 1024, [], "b"),
        # The shipped file at 1,024 agents is 4 x as dense as at 256 (one 240 m loop): about 100 peers
        # within 12 m. The same neighbourhood as 256 agents at 12 m: 1,024 at 3 m.
        ("conf/large.xml", 256, [], "d"), ("conf/large.xml", 1024, ["twr_range_m=3"], "e")]
per = {b: {} for b in bins}
print("binary conf agents cpu_s cpu_s_per_agent_s pair_range_hz frames_collided frames_sent frames_refused")
for conf, n, more, key in runs:
    for b in bins:
        cpu, pas, j = cost(b, conf, n, more)
        per[b][key] = pas
        label = f"{conf} {n}" + (f" ({' '.join(more)})" if more else "")
        print(f"{b} {label} {cpu:.3f} {pas:.6f} {j['pair_range_hz']:.3f} {j['frames_collided']} {j['frames_sent']} "
              f"{j['frames_refused']}", flush=True)
for b in bins:
    p = per[b]
    print(f"{b}: ratio 1024 (large.xml) / 8 (large.xml, nobody in range) per agent-second: {p['b'] / p['a']:.2f}")
    print(f"{b}: ratio 1024 (large.xml) / 8 (parameters.xml, all in range) per agent-second: {p['b'] / p['c']:.2f}")
    print(f"{b}: ratio 1024 at 3 m / 8 (parameters.xml, all in range): {p['e'] / p['c']:.2f}   "
          f"1024 at 3 m / 256 at 12 m: {p['e'] / p['d']:.2f}")
PY
