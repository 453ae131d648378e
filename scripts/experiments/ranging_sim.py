#!/usr/bin/env python3
"""Issue 23 (docs/ranging.md): TDMA vs broadcast swarm ranging in the simulator.

Two tables, every run on the serial engine, each grid point over --seeds seeds (--first-seed .. + S - 1, default 1..S):
  * rates: full coverage, all agents in range, scheme cicu: pair_range_hz, frames_collided per
    agent-second, for N in --agents, both protocols (broadcast with --backoff modes);
  * schemes: limited coverage, every scheme (pairwise: TDMA only, see docs/ranging.md), N in --agents:
    median RMSE and mean NEES with 95 % bootstrap CIs (scripts/stats/intervals.py), the paired median
    RMSE difference broadcast - tdma per scheme (a verdict only where its interval excludes 0), and
    whether the mean NEES lies in the chi^2 band of 2 M degrees of freedom.
Prints Markdown; --json FILE keeps every run's numbers.
    scripts/experiments/ranging_sim.py --binary build/.../swarmulator --seeds 30 --agents 8,16,32 --jobs 2
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, "scripts", "stats"))
import intervals  # noqa: E402
from scipy import stats as st  # noqa: E402

SCHEMES = ["simple", "cu", "cicu", "ci", "pairwise"]


def run(binary, sets):
    fd, out = tempfile.mkstemp(suffix=".json")
    os.close(fd)
    cmd = [binary, "--engine", "serial", "--quiet", "--no-window", "--summary", out]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if p.returncode != 0:
        os.remove(out)
        sys.exit(f"run failed (exit {p.returncode}): {' '.join(cmd)}\n{p.stdout}{p.stderr}")
    with open(out) as f:
        j = json.load(f)
    os.remove(out)
    keep = {k: j.get(k) for k in ("rmse_m", "nees", "pair_range_hz", "frames_collided", "frames_sent", "frames_half_duplex",
                                  "frames_received", "sim_time_s", "agents", "wall_s")}
    for k in ("rmse_m", "nees", "pair_range_hz"):
        if keep[k] is None or keep[k] != keep[k]:
            sys.exit(f"run gave no {k}: {' '.join(cmd)}")
    return keep


def read_runs(path):
    """A --json file's runs, keyed as the grid's jobs are."""
    with open(path) as f:
        out = {}
        for k, v in json.load(f).items():
            t, n, name, sch, s = k.split("|")
            out[(t, int(n), name, sch, int(s))] = v
        return out


def chi2_band(m):
    return st.chi2.ppf(0.025, 2 * m) / m, st.chi2.ppf(0.975, 2 * m) / m


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", default=os.path.join(REPO, "swarmulator"))
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--first-seed", type=int, default=1, help="seeds first-seed .. first-seed + seeds - 1")
    ap.add_argument("--agents", default="8,16,32")
    ap.add_argument("--duration", type=float, default=65.0)
    ap.add_argument("--backoff", default="adaptive,random")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--schemes", default=",".join(SCHEMES), help="the schemes table's schemes (default: all)")
    ap.add_argument("--only", choices=["rates", "schemes", "both"], default="both")
    ap.add_argument("--extra", action="append", default=[], help="KEY=VALUE for every run (e.g. bcast_fuse_hz=0)")
    ap.add_argument("--json", help="write every run's numbers here")
    ap.add_argument("--load", action="append", default=[], help="take runs from such a file instead of running them")
    ap.add_argument("--versus", help="a --json file of the same grid from another build: adds a table of the paired "
                                     "differences this - that over the same seeds (e.g. a fix against its parent)")
    a = ap.parse_args()
    ns = [int(x) for x in a.agents.split(",")]
    schemes = a.schemes.split(",")
    seeds = range(a.first_seed, a.first_seed + a.seeds)
    base = [f"duration_s={a.duration}"] + a.extra
    jobs = {}
    protos = [("tdma", ["ranging_protocol=tdma"])] + [
        (f"broadcast/{b}", ["ranging_protocol=broadcast", f"bcast_backoff={b}"]) for b in a.backoff.split(",")]
    if a.only in ("rates", "both"):
        for n in ns:
            for name, sets in protos:
                for s in seeds:
                    jobs[("rates", n, name, "cicu", s)] = base + sets + [f"agents={n}", "coverage=full", "scheme=cicu", f"seed={s}"]
    if a.only in ("schemes", "both"):
        for n in ns:
            for name, sets in protos[:2]:  # tdma and the default broadcast mode
                for sch in schemes:
                    if sch == "pairwise" and name != "tdma":
                        continue
                    for s in seeds:
                        jobs[("schemes", n, name, sch, s)] = base + sets + [f"agents={n}", "coverage=limited", f"scheme={sch}",
                                                                           f"seed={s}"]
    res = {}
    for path in a.load:
        res.update(read_runs(path))
    todo = {k: v for k, v in jobs.items() if k not in res}
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futs = {ex.submit(run, a.binary, v): k for k, v in todo.items()}
        for f in cf.as_completed(futs):
            res[futs[f]] = f.result()
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"|".join(map(str, k)): v for k, v in sorted(res.items(), key=lambda kv: str(kv[0]))}, f, indent=1)

    def series(table, n, name, sch, key):
        return [res[(table, n, name, sch, s)][key] for s in seeds]

    if a.only in ("rates", "both"):
        print(f"### Rates: full coverage, all in range, cicu, {a.seeds} seeds, {a.duration:g} s\n")
        print("| N | protocol | pair_range_hz (mean, 95 % CI) | receptions lost to collisions | lost to half duplex |")
        print("|---|---|---|---|---|")
        for n in ns:
            for name, _ in protos:
                hz = intervals.interval(series("rates", n, name, "cicu", "pair_range_hz"), stat="mean")
                sent = sum(v or 0 for v in series("rates", n, name, "cicu", "frames_sent"))
                col = sum(v or 0 for v in series("rates", n, name, "cicu", "frames_collided"))
                hd = sum(v or 0 for v in series("rates", n, name, "cicu", "frames_half_duplex"))
                rx = sent * (n - 1)  # receptions: every frame at each of the others (all in range)
                ratio = (f"{100 * col / rx:.2f} %" if sent else "n/a (ideal radio)")
                hdr = (f"{100 * hd / rx:.2f} %" if sent else "n/a")
                print(f"| {n} | {name} | {hz.fmt(2)} | {ratio} | {hdr} |")
        print()
    if a.only in ("schemes", "both"):
        lo, hi = chi2_band(a.seeds)
        print(f"### Schemes: limited coverage, {a.seeds} seeds, {a.duration:g} s (NEES band for M = {a.seeds}: "
              f"[{lo:.2f}, {hi:.2f}])\n")
        print("| N | scheme | protocol | pair_range_hz | median RMSE m (95 % CI) | mean NEES (95 % CI) | in band | "
              "RMSE broadcast - tdma (paired, median) |")
        print("|---|---|---|---|---|---|---|---|")
        bname = protos[1][0]
        for n in ns:
            for sch in schemes:
                for name, _ in protos[:2]:
                    if sch == "pairwise" and name != "tdma":
                        continue
                    r = series("schemes", n, name, sch, "rmse_m")
                    e = series("schemes", n, name, sch, "nees")
                    hz = sum(series("schemes", n, name, sch, "pair_range_hz")) / a.seeds
                    ri = intervals.interval(r, stat="median")
                    ei = intervals.interval(e, stat="mean")
                    band = "yes" if lo <= ei.value <= hi else "no"
                    diff = ""
                    if name != "tdma":
                        d = intervals.paired_difference(r, series("schemes", n, "tdma", sch, "rmse_m"), stat="median")
                        diff = f"{d.fmt(4)} {intervals.ranking_verdict(d)}"
                    print(f"| {n} | {sch} | {name} | {hz:.2f} | {ri.fmt(4)} | {ei.fmt(2)} | {band} | {diff} |")
        print()
    if a.versus:
        versus(a.versus, res, jobs, a, ns, schemes, protos, seeds)


def versus(path, res, jobs, a, ns, schemes, protos, seeds):
    """This build's runs against another build's of the same grid, paired by seed."""
    other = read_runs(path)
    missing = [k for k in jobs if k not in other]
    if missing:
        sys.exit(f"{path}: {len(missing)} runs of this grid are not in it (e.g. {'|'.join(map(str, missing[0]))})")

    def pair(key, stat, table, n, name, sch):
        mine = [res[(table, n, name, sch, s)][key] for s in seeds]
        theirs = [other[(table, n, name, sch, s)][key] for s in seeds]
        changed = sum(x != y for x, y in zip(mine, theirs))
        d = intervals.paired_difference(mine, theirs, stat=stat)
        return f"{d.fmt(4)} {intervals.ranking_verdict(d)}", changed

    print(f"### This build - {os.path.basename(path)} (paired over seeds {seeds[0]}..{seeds[-1]})\n")
    print("| table | N | scheme | protocol | difference (95 % CI) | seeds that changed |")
    print("|---|---|---|---|---|---|")
    for n in ns:
        if a.only in ("rates", "both"):
            for name, _ in protos:
                d, c = pair("pair_range_hz", "mean", "rates", n, name, "cicu")
                print(f"| rates: pair_range_hz, mean | {n} | cicu | {name} | {d} | {c} |")
        if a.only in ("schemes", "both"):
            for sch in schemes:
                for name, _ in protos[:2]:
                    if sch == "pairwise" and name != "tdma":
                        continue
                    d, c = pair("rmse_m", "median", "schemes", n, name, sch)
                    print(f"| schemes: RMSE m, median | {n} | {sch} | {name} | {d} | {c} |")
    print()


if __name__ == "__main__":
    main()
