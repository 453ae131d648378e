#!/usr/bin/env python3
"""Peers that lie and frames that are forged, in the simulator (issue 24 items 2-3, docs/security.md
"In the simulator"): every attack of the preference `adversary` against every scheme, the honest agents'
RMSE and NEES with the defences off and on, the detection time, the false exclusions, and the cost.

Scenario: 8 agents, limited coverage, 10 Hz ranging, 65 s, seeds 1..S (30 by default); the attacker
is agent 3 (`adversary_agents=3`). The defence is the pair peer_auth (MAC and counter) + peer_check
(the per-peer windowed NIS test); "off" turns both off, "on" both on (the MAC changes no result of an
honest run, tests/adversary). Per run, the honest agents' RMSE is sqrt(mean over agents != 3 of their
rmse^2) and their NEES the mean of theirs; per configuration the median RMSE over seeds with a 95 %
percentile-bootstrap CI (2,000 resamples of the seeds), and the mean NEES. Detection time of a run:
the latest, over the honest agents, of the first time each excluded agent 3, after the attack's start.
Acceptance (issue 24): one liar (offset 5 m, variance 1e-6): median honest RMSE with the defence within
1.25x of the liar-free run (defence off) for every scheme, with the CI of the ratio (seeds paired),
the liar excluded within 2 s, and no honest peer excluded in the liar-free runs. Beside it, the ratio
to the run where agent 3 is heard by nobody ("agent 3 silent", every exchange with it jammed): what
the honest agents keep once a liar is excluded, the floor of any exclusion defence.

The cost: the liar-free run of each scheme timed with the defence off and on, alternating, best of
--reps in-process wall_s, in this one invocation: the ratio on/off.

Usage (repository root): scripts/experiments/security_sim.py [--seeds 30] [--jobs 2] [--reps 5]
                         [--swarmulator PATH] [--out results.json]
                         [--ratio-only] (the acceptance ratio and its two floors, e.g. with --seeds 200)
                         [--offset-sweep 0.3,1,3] (range_offset at each offset, every scheme)
                         [--paired-floors] (with --ratio-only: also the geometric mean of the per-seed
                         ratios and the exchanges the honest agents spend, defended vs the floors)
                         [--only replay,forge] [--schemes pairwise] (those attacks and schemes, with the
                         attack-free rows beside them; the acceptance and cost tables need --only to hold liar, which brings
                         the two floors' runs with it)
                         [--protocol broadcast] (every run on broadcast swarm ranging: liar, range_offset and
                         jam at the agents' radios; simple, CU, CI-CU and ci)
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import random
import resource
import statistics
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from summary_run import sets_args, summary_run  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BASE = ["agents=8", "coverage=limited", "ranging_hz=10", "duration_s=65"]
LIAR = 3
LIAR_SETS = ["adversary=liar", "adversary_agents=3", "adversary_offset_m=5", "adversary_var_m2=1e-6"]
# The schemes whose receiver fuses a peer's claimed estimate (a liar's target), and with the joint filter.
PEER_SCHEMES = ["simple", "cu", "cicu", "ci", "pairwise"]
ALL_SCHEMES = PEER_SCHEMES + ["central"]
ATTACKS = {  # name: (preferences, schemes it applies to, start_s[, the defences it runs with])
    "none": ([], ALL_SCHEMES, 0.0),
    "liar": (LIAR_SETS, PEER_SCHEMES, 0.0),
    # The liar excluded and never given a probe turn again (every slot to the honest peers): with the liar's
    # ranges never fused, what an exclusion defence keeps at best; beside "agent 3 silent", whose slots are lost.
    "liar, no probes": (LIAR_SETS + ["peer_check_probe=1000000"], PEER_SCHEMES, 0.0, ["on"]),
    # The derived chi-square bound (src/adversary/peer_check.h), instead of the fixed one.
    "none, chi2 rule": (["peer_check_rule=chi2"], PEER_SCHEMES, 0.0, ["on"]),
    "liar, chi2 rule": (LIAR_SETS + ["peer_check_rule=chi2"], PEER_SCHEMES, 0.0, ["on"]),
    "drifting liar": (["adversary=liar", "adversary_agents=3", "adversary_offset_m=0", "adversary_drift_mps=0.2",
                       "adversary_start_s=20"], PEER_SCHEMES, 20.0),
    "range_offset": (["adversary=range_offset", "adversary_agents=3", "adversary_offset_m=1"],
                     ALL_SCHEMES, 0.0),
    "jam": (["adversary=jam", "adversary_agents=3", "adversary_jam_loss=0.5"],
            ALL_SCHEMES, 0.0),
    # Agent 3 heard by nobody (every exchange with it lost): what the honest agents have once a liar is
    # excluded for good, the best any exclusion can do.
    "agent 3 silent": (["adversary=jam", "adversary_agents=3", "adversary_jam_loss=1"],
                       PEER_SCHEMES, 0.0),
    # simple, cu, cicu, ci: the v1 Final; pairwise: its v2 frames, Reports into the victims' live exchanges with
    # agent 3 and requests in its name (src/adversary/bystander.h).
    "replay": (["adversary=replay", "adversary_agents=3", "adversary_delay_s=2", "adversary_rate_hz=10"],
               PEER_SCHEMES, 0.0),
    "forge": (["adversary=forge", "adversary_agents=3", "adversary_offset_m=5", "adversary_rate_hz=10"],
              PEER_SCHEMES, 0.0),
}
# The runs --ratio-only makes: the acceptance's pair and the two floors.
RATIO_RUNS = {("none", "off"), ("liar", "on"), ("liar, no probes", "on"), ("agent 3 silent", "off")}
DEFENCE = {"off": ["peer_auth=off", "peer_check=off"], "on": ["peer_auth=on", "peer_check=on"]}


def cpu_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(binary, sets, tmp):
    return summary_run(binary, ["--engine", "serial", "--no-window"] + sets_args(sets), cwd=REPO, who="security_sim.py",
                       tmp_dir=tmp)


def reduce(j, start_s):
    honest = [a for a in j["per_agent"] if a["id"] != LIAR]
    rmse = math.sqrt(sum(a["rmse_m"] ** 2 for a in honest) / len(honest))
    nees = sum(a["nees"] for a in honest) / len(honest)
    det, false_excl = 0.0, 0
    for a in honest:
        blocks = a.get("blocked_peers", [])
        first = [b["at_s"] for b in blocks if b["peer"] == LIAR]
        det = max(det, (first[0] - start_s) if first else math.inf)
        false_excl += sum(1 for b in blocks if b["peer"] != LIAR)
    return {"rmse": rmse, "nees": nees, "detect_s": det, "false_excl": false_excl,
            "forged_dropped": j.get("frames_forged_dropped", 0), "replayed_dropped": j.get("frames_replayed_dropped", 0),
            "injected": sum(a.get("frames_injected", 0) for a in j["per_agent"]), "wall_s": j["wall_s"],
            "fused": sum(a.get("twr_fused_adversary", 0) for a in honest),
            "applied": sum(a.get("twr_applied", 0) for a in honest), "excluded": sum(a.get("twr_excluded", 0) for a in honest)}


def boot(xs, stat, rng, n=2000):
    vals = sorted(stat([xs[rng.randrange(len(xs))] for _ in xs]) for _ in range(n))
    return vals[int(0.025 * n)], vals[int(0.975 * n) - 1]


def ratio_ci(num, den, rng, n=2000):
    """Median(num)/median(den) with seeds paired (num[i], den[i] share seed i): percentile bootstrap."""
    k = len(num)
    vals = []
    for _ in range(n):
        idx = [rng.randrange(k) for _ in range(k)]
        vals.append(statistics.median(num[i] for i in idx) / statistics.median(den[i] for i in idx))
    vals.sort()
    return statistics.median(num) / statistics.median(den), vals[int(0.025 * n)], vals[int(0.975 * n) - 1]


def geo_ci(num, den, rng, n=2000):
    """Geometric mean of the per-seed ratios num[i]/den[i] (seeds paired), percentile bootstrap."""
    logs = [math.log(x / y) for x, y in zip(num, den)]
    k = len(logs)
    vals = sorted(statistics.mean(logs[rng.randrange(k)] for _ in range(k)) for _ in range(n))
    return math.exp(statistics.mean(logs)), math.exp(vals[int(0.025 * n)]), math.exp(vals[int(0.975 * n) - 1])


def fmt_det(d):
    return "never" if math.isinf(d) else f"{d:.2f}"


def print_cost(cost, reps):
    print("\n## Cost: liar-free run, defence on / off, best of", reps, "in-process wall_s and median process CPU time,"
          " this invocation\n")
    print("| scheme | wall off [ms] | wall on [ms] | wall ratio | CPU off [ms] | CPU on [ms] | CPU ratio |")
    print("|---|---|---|---|---|---|---|")
    for sc, b in cost.items():
        print(f"| {sc} | {1e3 * b['off']:.1f} | {1e3 * b['on']:.1f} | {b['on'] / b['off']:.3f} |"
              f" {1e3 * b['cpu_off']:.1f} | {1e3 * b['cpu_on']:.1f} | {b['cpu_on'] / b['cpu_off']:.3f} |")


def offset_sweep(a, offsets):
    """range_offset on agent 3's links at each offset, every scheme, defence off and on: the honest RMSE, the
    false exclusions and whether agent 3 is excluded within the run (docs/security.md, range_offset)."""
    schemes = ATTACKS["range_offset"][1]
    res = {}
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(a.jobs) as ex:
        futs = {}
        for off in offsets:
            for sc in schemes:
                for dname, dsets in DEFENCE.items():
                    for seed in range(1, a.seeds + 1):
                        cfg = BASE + [f"scheme={sc}", f"seed={seed}", "adversary=range_offset", "adversary_agents=3",
                                      f"adversary_offset_m={off}"] + dsets
                        futs[ex.submit(run, a.swarmulator, cfg, tmp)] = (off, sc, dname, seed)
        for seed in range(1, a.seeds + 1):
            for sc in schemes:
                futs[ex.submit(run, a.swarmulator, BASE + [f"scheme={sc}", f"seed={seed}"], tmp)] = (0.0, sc, "off", seed)
        for f in cf.as_completed(futs):
            off, sc, dname, seed = futs[f]
            res.setdefault((off, sc, dname), {})[seed] = reduce(f.result(), 0.0)
    seeds = list(range(1, a.seeds + 1))
    rng = random.Random(24)
    print(f"# range_offset on agent 3's links, {a.seeds} seeds: honest median RMSE over the attack-free run's (paired CI)\n")
    print("| offset m | scheme | defence off / attack-free | defence on / attack-free | agent 3 excluded (runs) |"
          " median detection s | false exclusions (runs) |")
    print("|---|---|---|---|---|---|---|")
    for off in offsets:
        for sc in schemes:
            ref = [res[(0.0, sc, "off")][x]["rmse"] for x in seeds]
            r_off = ratio_ci([res[(off, sc, "off")][x]["rmse"] for x in seeds], ref, rng)
            r_on = ratio_ci([res[(off, sc, "on")][x]["rmse"] for x in seeds], ref, rng)
            det = [res[(off, sc, "on")][x]["detect_s"] for x in seeds]
            fe = [res[(off, sc, "on")][x]["false_excl"] for x in seeds]
            caught = sum(1 for x in det if not math.isinf(x))
            print(f"| {off:g} | {sc} | {r_off[0]:.2f} ({r_off[1]:.2f}-{r_off[2]:.2f}) | {r_on[0]:.2f} ({r_on[1]:.2f}-{r_on[2]:.2f}) |"
                  f" {caught}/{len(det)} | {fmt_det(statistics.median(det))} | {sum(fe)} ({sum(1 for x in fe if x)}) |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--swarmulator", default=os.path.join(REPO, "swarmulator"))
    ap.add_argument("--out", default="")
    ap.add_argument("--cost-only", action="store_true", help="only the cost table (the runs take long on a busy machine)")
    ap.add_argument("--ratio-only", action="store_true",
                    help="only the acceptance ratio: the liar with the defence over the liar-free run, e.g. with --seeds 200")
    ap.add_argument("--offset-sweep", default="",
                    help="only range_offset at these offsets (comma-separated metres, e.g. 0.3,1,3): what the defence sees of it")
    ap.add_argument("--paired-floors", action="store_true",
                    help="with --ratio-only: the per-seed paired ratios (geometric mean) and the TWR updates applied and "
                         "the probe turns of the honest agents, defended vs the two floors")
    ap.add_argument("--only", default="", help="only these attacks (comma-separated names of ATTACKS; 'none' is added)")
    ap.add_argument("--schemes", default="", help="only these schemes (comma-separated)")
    ap.add_argument("--protocol", choices=["tdma", "broadcast"], default="tdma",
                    help="the ranging protocol of every run; broadcast has no bystander (no replay, forge), no pairwise"
                         " or central, and no turns to give away ('liar, no probes' is then the liar's own run)")
    a = ap.parse_args()
    if a.protocol == "broadcast":
        BASE.append("ranging_protocol=broadcast")
        for k in ("replay", "forge"):
            del ATTACKS[k]
        for k, (sets, schemes, start, *rest) in list(ATTACKS.items()):
            ATTACKS[k] = (sets, [sc for sc in schemes if sc not in ("pairwise", "central")], start, *rest)
    if a.only or a.schemes:  # a subset: the attack-free rows stay for reference
        names = [x.strip() for x in a.only.split(",") if x.strip()] or list(ATTACKS)
        unknown = [x for x in names if x not in ATTACKS]
        if unknown:
            ap.error(f"--only: unknown attack(s) {unknown}; known: {list(ATTACKS)}")
        if "liar" in names:  # the acceptance table divides by its floors: their runs come with it
            names += ["liar, no probes", "agent 3 silent"]
        keep = [x.strip() for x in a.schemes.split(",") if x.strip()]
        for k in list(ATTACKS):
            if k != "none" and k not in names:
                del ATTACKS[k]
                continue
            sets, schemes, start, *rest = ATTACKS[k]
            ATTACKS[k] = (sets, [sc for sc in schemes if not keep or sc in keep], start, *rest)
    if a.offset_sweep:
        offset_sweep(a, [float(x) for x in a.offset_sweep.split(",")])
        return
    rng = random.Random(24)
    res = {}
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(a.jobs) as ex:
        futs = {}
        for att, (sets, schemes, start, *only) in ({} if a.cost_only else ATTACKS).items():
            for sc in schemes:
                for dname, dsets in DEFENCE.items():
                    if only and dname not in only[0]:
                        continue
                    if a.ratio_only and (att, dname) not in RATIO_RUNS:
                        continue
                    if a.ratio_only and sc not in ATTACKS["liar"][1]:
                        continue
                    for seed in range(1, a.seeds + 1):
                        cfg = BASE + [f"scheme={sc}", f"seed={seed}"] + sets + dsets
                        futs[ex.submit(run, a.swarmulator, cfg, tmp)] = (att, sc, dname, seed, start)
        for f in cf.as_completed(futs):
            att, sc, dname, seed, start = futs[f]
            res.setdefault((att, sc, dname), {})[seed] = reduce(f.result(), start)
        # The cost: liar-free runs, defence off and on alternating, best of reps (in-process wall_s).
        # Also the CPU time of each run (getrusage of the children, one run at a time): on a shared machine
        # the wall time measures the other jobs more than this one.
        cost = {}
        for sc in ([] if a.ratio_only or "liar" not in ATTACKS else ATTACKS["none"][1]):
            best = {"off": math.inf, "on": math.inf}
            cpu = {"off": [], "on": []}
            for _ in range(a.reps):
                for dname, dsets in DEFENCE.items():
                    c0 = cpu_s()
                    best[dname] = min(best[dname], run(a.swarmulator, BASE + [f"scheme={sc}", "seed=1"] + dsets, tmp)["wall_s"])
                    cpu[dname].append(cpu_s() - c0)
            cost[sc] = best | {"cpu_off": statistics.median(cpu["off"]), "cpu_on": statistics.median(cpu["on"])}
    seeds = list(range(1, a.seeds + 1))
    if a.cost_only:
        res = None

    def col(att, sc, d, key):
        return [res[(att, sc, d)][s][key] for s in seeds]

    if res is None:
        print_cost(cost, a.reps)
        return
    if a.ratio_only:
        print(f"# One liar (5 m, 1e-6) with the defence over the liar-free run (defence off), {a.seeds} seeds paired;"
              " the floors: the liar never probed once excluded, agent 3 silent\n")
        print("| scheme | liar, defence on / liar-free (95 % CI) | liar, no probes / liar-free | agent 3 silent / liar-free |"
              " liar on / liar, no probes | liar ranges fused | liar excluded <= 2 s |")
        print("|---|---|---|---|---|---|---|")
        for sc in ATTACKS["liar"][1]:
            ref = col("none", sc, "off", "rmse")
            r = ratio_ci(col("liar", sc, "on", "rmse"), ref, rng)
            nop = ratio_ci(col("liar, no probes", sc, "on", "rmse"), ref, rng)
            sil = ratio_ci(col("agent 3 silent", sc, "off", "rmse"), ref, rng)
            vs = ratio_ci(col("liar", sc, "on", "rmse"), col("liar, no probes", sc, "on", "rmse"), rng)
            det = col("liar", sc, "on", "detect_s")
            print(f"| {sc} | {r[0]:.3f} ({r[1]:.3f}-{r[2]:.3f}) | {nop[0]:.3f} ({nop[1]:.3f}-{nop[2]:.3f}) |"
                  f" {sil[0]:.3f} ({sil[1]:.3f}-{sil[2]:.3f}) | {vs[0]:.3f} ({vs[1]:.3f}-{vs[2]:.3f}) |"
                  f" {sum(col('liar', sc, 'on', 'fused'))} | {sum(1 for x in det if x <= 2.0)}/{len(det)} |")
        if a.paired_floors:
            print("\n# The same runs, seeds paired: geometric mean of the per-seed ratios (95 % CI), and per run the honest"
                  " agents' TWR updates applied and exchanges spent on an excluded peer (tested, not fused)\n")
            print("| scheme | defended / silent | no probes / silent | defended / no probes | defended worse than silent"
                  " (seeds) | applied: liar-free / defended / no probes / silent | excluded turns: defended / no probes |")
            print("|---|---|---|---|---|---|---|")
            for sc in ATTACKS["liar"][1]:
                on, nop, sil = col("liar", sc, "on", "rmse"), col("liar, no probes", sc, "on", "rmse"), col("agent 3 silent", sc, "off", "rmse")
                g = [geo_ci(x, y, rng) for x, y in ((on, sil), (nop, sil), (on, nop))]
                app = [statistics.mean(col(k, sc, d, "applied")) for k, d in
                       (("none", "off"), ("liar", "on"), ("liar, no probes", "on"), ("agent 3 silent", "off"))]
                exc = [statistics.mean(col(k, sc, "on", "excluded")) for k in ("liar", "liar, no probes")]
                print(f"| {sc} | " + " | ".join(f"{x[0]:.3f} ({x[1]:.3f}-{x[2]:.3f})" for x in g) +
                      f" | {sum(1 for x, y in zip(on, sil) if x > y)}/{len(on)} | " + " / ".join(f"{x:.0f}" for x in app) +
                      f" | {exc[0]:.0f} / {exc[1]:.0f} |")
        return
    print(f"# Security in the simulator: 8 agents, limited, 10 Hz, 65 s, {a.protocol}, {a.seeds} seeds, attacker agent {LIAR}\n")
    print("| attack | scheme | defence | honest median RMSE [m] (95 % CI) | honest mean NEES | detection s (median / max) |"
          " runs excluded <= 2 s | false exclusions (runs) | agent 3's ranges fused | forged / replayed dropped of injected |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for att, (_, schemes, _, *only) in ATTACKS.items():
        for sc in schemes:
            for d in (only[0] if only else DEFENCE):
                r = col(att, sc, d, "rmse")
                lo, hi = boot(r, statistics.median, rng)
                nees = statistics.mean(col(att, sc, d, "nees"))
                det = col(att, sc, d, "detect_s")
                fe = col(att, sc, d, "false_excl")
                inj = sum(col(att, sc, d, "injected"))
                drop = sum(col(att, sc, d, "forged_dropped")) + sum(col(att, sc, d, "replayed_dropped"))
                if d == "off" or att == "none":
                    det_s, within = "-", "-"
                else:
                    det_s = f"{fmt_det(statistics.median(det))} / {fmt_det(max(det))}"
                    within = f"{sum(1 for x in det if x <= 2.0)}/{len(det)}"
                print(f"| {att} | {sc} | {d} | {statistics.median(r):.3f} ({lo:.3f}-{hi:.3f}) | {nees:.1f} | {det_s} | {within} |"
                      f" {sum(fe)} ({sum(1 for x in fe if x)}) | {sum(col(att, sc, d, 'fused'))} | {drop} / {inj} |")
    # Attacks on the frames: the honest RMSE over the attack-free run's, seeds paired, and whether the defended
    # runs are the attack-free runs (every injected frame dropped: the same RMSE in every seed).
    frame_attacks = [x for x in ("replay", "forge") if x in ATTACKS]
    if frame_attacks:
        print("\n## Forged and replayed frames: honest median RMSE over the attack-free run's (defence off), seeds paired\n")
        print("| attack | scheme | defence off / attack-free (95 % CI) | defence on / attack-free | defended runs equal to"
              " attack-free (RMSE, every seed) | dropped / injected (defence on) | dropped (defence off) |")
        print("|---|---|---|---|---|---|---|")
        for att in frame_attacks:
            for sc in ATTACKS[att][1]:
                ref = col("none", sc, "off", "rmse")
                r_off = ratio_ci(col(att, sc, "off", "rmse"), ref, rng)
                r_on = ratio_ci(col(att, sc, "on", "rmse"), ref, rng)
                same = sum(1 for x, y in zip(col(att, sc, "on", "rmse"), ref) if x == y)
                inj = sum(col(att, sc, "on", "injected"))
                drop = sum(col(att, sc, "on", "forged_dropped")) + sum(col(att, sc, "on", "replayed_dropped"))
                drop_off = sum(col(att, sc, "off", "forged_dropped")) + sum(col(att, sc, "off", "replayed_dropped"))
                print(f"| {att} | {sc} | {r_off[0]:.2f} ({r_off[1]:.2f}-{r_off[2]:.2f}) | {r_on[0]:.3f} ({r_on[1]:.3f}-{r_on[2]:.3f}) |"
                      f" {same}/{len(ref)} | {drop} / {inj} | {drop_off} |")
    if "liar" not in ATTACKS:
        if a.out:
            with open(a.out, "w") as f:
                json.dump({"|".join(map(str, k)): v for k, v in res.items()}, f, indent=1)
        return
    print("\n## Acceptance: one liar (5 m, 1e-6) vs the liar-free run (defence off), seeds paired\n")
    print("| scheme | liar, defence on / liar-free (95 % CI) | liar, defence off / liar-free | agent 3 silent / liar-free |"
          " liar, defence on / agent 3 silent | liar, no probes / liar-free | liar ranges fused | liar excluded <= 2 s |"
          " max detection s | honest peers excluded in liar-free runs (defence on) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for sc in ATTACKS["liar"][1]:
        ref = col("none", sc, "off", "rmse")
        on = ratio_ci(col("liar", sc, "on", "rmse"), ref, rng)
        off = ratio_ci(col("liar", sc, "off", "rmse"), ref, rng)
        silent = ratio_ci(col("agent 3 silent", sc, "off", "rmse"), ref, rng)
        vs_silent = ratio_ci(col("liar", sc, "on", "rmse"), col("agent 3 silent", sc, "off", "rmse"), rng)
        nop = ratio_ci(col("liar, no probes", sc, "on", "rmse"), ref, rng)
        det = col("liar", sc, "on", "detect_s")
        fe = col("none", sc, "on", "false_excl")
        print(f"| {sc} | {on[0]:.2f} ({on[1]:.2f}-{on[2]:.2f}) | {off[0]:.1f} ({off[1]:.1f}-{off[2]:.1f}) |"
              f" {silent[0]:.2f} ({silent[1]:.2f}-{silent[2]:.2f}) | {vs_silent[0]:.2f} ({vs_silent[1]:.2f}-{vs_silent[2]:.2f}) |"
              f" {nop[0]:.2f} ({nop[1]:.2f}-{nop[2]:.2f}) | {sum(col('liar', sc, 'on', 'fused'))} |"
              f" {sum(1 for x in det if x <= 2.0)}/{len(det)} | {fmt_det(max(det))} | {sum(fe)} in {sum(1 for x in fe if x)} of {len(fe)} runs |")
    print_cost(cost, a.reps)
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"|".join(map(str, k)): v for k, v in res.items()} | {"cost": cost}, f, indent=1)


if __name__ == "__main__":
    main()
