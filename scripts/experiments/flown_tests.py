#!/usr/bin/env python3
"""The thesis's flown tests in simulation (issue 15): the Cyberzoo square
(conf/cyberzoo.xml) and the small greenhouse (conf/greenhouse_small.xml), each
with no ranging (ranging_hz=0) and the schemes simple / CU / CI-CU, S seeds
each; and one agent on the default rectangle (limited coverage) with flow off
and on. Writes the table and the bar plot into docs/flown_tests.md (between
its result markers) and docs/flown_tests.png, and prints the table.

Runs ./swarmulator --summary per run (the worker's figures are a `group` of the
summary, which the sweep table does not carry), at most --jobs at a time.

    scripts/experiments/flown_tests.py [--seeds 30] [--bin ./swarmulator] [--jobs 2] [--no-write]
        [--set KEY=VALUE]...   (e.g. --set errors=measured: issue 20; written into its own result block
                                with 95 % intervals of the means)
"""
import argparse
import concurrent.futures as cf
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from summary_run import sets_args, summary_run  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DOC = os.path.join(ROOT, "docs", "flown_tests.md")
PNG = os.path.join(ROOT, "docs", "flown_tests.png")
BEGIN, END = "<!-- flown_tests.py results: begin -->", "<!-- flown_tests.py results: end -->"
# Runs with --set (issue 20: errors=measured) go into a block of their own, named by the settings.
PNG_SET = os.path.join(ROOT, "docs", "flown_tests_measured.png")

SCHEMES = [("no ranging", ["ranging_hz=0"]), ("simple", ["scheme=simple"]), ("CU", ["scheme=cu"]),
           ("CI-CU", ["scheme=cicu"])]
# Mean RMSE of the real flights as the thesis reports them [m] (None: not reported).
FLOWN_CYBERZOO = {"no ranging": 0.44, "simple": 0.28, "CU": 0.17, "CI-CU": 0.13}
FLOWN_GREENHOUSE_WORKER = {"no ranging": 0.6, "simple": None, "CU": 0.29, "CI-CU": None}


def run(binary, conf, seed, sets):
    return summary_run(binary, ["--conf", conf, "--engine", "serial", "--seed", str(seed)] + sets_args(sets), cwd=ROOT,
                       who="flown_tests.py")


def batch(ex, binary, conf, seeds, sets):
    return list(ex.map(lambda sd: run(binary, conf, sd, sets), seeds))


def stats(values):
    return statistics.mean(values), (statistics.stdev(values) if len(values) > 1 else 0.0)


def group(summary, name):
    for g in summary.get("groups", []):
        if g["name"] == name:
            return g
    sys.exit(f"flown_tests.py: the summary has no group '{name}'")


def flow_counts(summaries):
    """Mean flow updates applied and frames dropped per agent and run, when the summary reports them."""
    ap = [a.get("flow_applied") for s in summaries for a in s["per_agent"]]
    dr = [a.get("flow_dropped") for s in summaries for a in s["per_agent"]]
    if any(v is None for v in ap + dr):
        return None
    return statistics.mean(ap), statistics.mean(dr)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--bin", default="./swarmulator")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--no-write", action="store_true", help="print only; leave docs/ alone")
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE for every run (e.g. errors=measured)")
    a = ap.parse_args()
    extra = list(a.set)
    binary = a.bin if os.path.isabs(a.bin) else os.path.join(ROOT, a.bin)
    seeds = range(1, a.seeds + 1)
    rows = {"cyberzoo": [], "greenhouse": [], "rectangle": []}
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for name, sets in SCHEMES:
            res = batch(ex, binary, "conf/cyberzoo.xml", seeds, extra + sets)
            rows["cyberzoo"].append((name, stats([r["rmse_m"] for r in res]), stats([r["nees"] for r in res]),
                                     FLOWN_CYBERZOO[name], flow_counts(res), [r["rmse_m"] for r in res]))
            print(f"cyberzoo {name}: done", file=sys.stderr)
        for name, sets in SCHEMES:
            res = batch(ex, binary, "conf/greenhouse_small.xml", seeds, extra + sets)
            w = [group(r, "worker") for r in res]
            rl = [group(r, "relays") for r in res]
            rows["greenhouse"].append((name, stats([g["rmse_m"] for g in w]), stats([g["nees"] for g in w]),
                                       FLOWN_GREENHOUSE_WORKER[name], stats([g["rmse_m"] for g in rl]),
                                       stats([g["nees"] for g in rl]), [g["rmse_m"] for g in w]))
            print(f"greenhouse {name}: done", file=sys.stderr)
        for flow in ("off", "on"):
            res = batch(ex, binary, "conf/parameters.xml", seeds, extra + ["agents=1", f"flow={flow}"])
            rows["rectangle"].append((flow, stats([r["rmse_m"] for r in res]), stats([r["nees"] for r in res]),
                                      flow_counts(res)))
            print(f"rectangle flow {flow}: done", file=sys.stderr)

    if extra:
        md = render_set(rows, a.seeds, extra)
        print(md)
        if not a.no_write:
            begin, end = set_markers(extra)
            write_doc(md, begin, end)
            plot(rows, a.seeds, PNG_SET)
        return
    md = render(rows, a.seeds)
    print(md)
    if not a.no_write:
        write_doc(md)
        plot(rows, a.seeds)


def set_markers(extra):
    tag = " ".join(extra)
    return f"<!-- flown_tests.py results ({tag}): begin -->", f"<!-- flown_tests.py results ({tag}): end -->"


def ci95(values):
    """Mean and its 95 % t-interval over the seeds."""
    from scipy import stats as st
    n = len(values)
    m = statistics.mean(values)
    h = st.t.ppf(0.975, n - 1) * statistics.stdev(values) / math.sqrt(n) if n > 1 else 0.0
    return m, m - h, m + h


def paired_ci(a, b):
    """Mean of the paired differences a - b over the seeds and its 95 % t-interval."""
    return ci95([x - y for x, y in zip(a, b)])


def render_set(rows, n_seeds, extra):
    tag = " ".join(f"`--set {e}`" for e in extra)
    out = [f"Generated by `scripts/experiments/flown_tests.py --seeds {n_seeds} {' '.join('--set ' + e for e in extra)}`: "
           f"{tag} on every run, seeds 1..{n_seeds}; mean RMSE with its 95 % interval (t, over the seeds), the band "
           "of the acceptance (flown ± 35 %), and the mean NEES.", ""]
    out += ["**Cyberzoo square** (`conf/cyberzoo.xml`, 4 agents, swarm RMSE)", "",
            "| scheme | RMSE [m] sim, mean [95 % CI] | flown | flown ± 35 % | inside | NEES sim |", "|---|---|---|---|---|---|"]
    for name, rm, ne, flown, _fc, vals in rows["cyberzoo"]:
        m, lo, hi = ci95(vals)
        inside = "yes" if 0.65 * flown <= m <= 1.35 * flown else "no"
        out.append(f"| {name} | {m:.3f} [{lo:.3f}, {hi:.3f}] | {flown:.2f} | {0.65 * flown:.3f}–{1.35 * flown:.3f} | "
                   f"{inside} | {ne[0]:.2f} |")
    order = sorted(rows["cyberzoo"], key=lambda r: -r[1][0])
    out += ["", "Ordering by mean RMSE (worst first), simulated: " + " > ".join(r[0] for r in order) +
            "; flown: no ranging > simple > CU > CI-CU. Paired differences of the mean RMSE (same seeds), 95 % CI:", ""]
    cz = {r[0]: r[5] for r in rows["cyberzoo"]}
    for a_, b_ in (("no ranging", "simple"), ("simple", "CU"), ("CU", "CI-CU"), ("simple", "CI-CU")):
        m, lo, hi = paired_ci(cz[a_], cz[b_])
        verdict = "excludes 0" if lo > 0 or hi < 0 else "includes 0: no ranking"
        out.append(f"* {a_} − {b_}: {m:+.3f} m [{lo:+.3f}, {hi:+.3f}] ({verdict})")
    out += ["", "**Small greenhouse** (`conf/greenhouse_small.xml`; the worker, agent 3)", "",
            "| scheme | worker RMSE [m] sim, mean [95 % CI] | flown | flown ± 35 % | inside | worker NEES sim | relays RMSE [m] |",
            "|---|---|---|---|---|---|---|"]
    for name, rm, ne, flown, rrm, _rne, vals in rows["greenhouse"]:
        m, lo, hi = ci95(vals)
        band = f"{0.65 * flown:.3f}–{1.35 * flown:.3f}" if flown is not None else "—"
        inside = ("yes" if 0.65 * flown <= m <= 1.35 * flown else "no") if flown is not None else "—"
        fl = f"≈{flown:.2f}" if flown is not None else "comparable"
        out.append(f"| {name} | {m:.3f} [{lo:.3f}, {hi:.3f}] | {fl} | {band} | {inside} | {ne[0]:.2f} | {rrm[0]:.3f} |")
    out += ["", "**One agent on the default rectangle** (`conf/parameters.xml`, `agents=1`, limited coverage)", "",
            "| flow | RMSE [m] | NEES |", "|---|---|---|"]
    for flow, rm, ne, _fc in rows["rectangle"]:
        out.append(f"| {flow} | {fmt(rm)} | {fmt(ne)} |")
    return "\n".join(out)


def fmt(ms):
    return f"{ms[0]:.3f} ± {ms[1]:.3f}"


def render(rows, n_seeds):
    out = [f"Generated by `scripts/experiments/flown_tests.py --seeds {n_seeds}`: mean ± standard deviation over "
           f"{n_seeds} seeds (seeds 1..{n_seeds}), each run's RMSE and mean NEES as in SPEC §6.", ""]
    out += ["**Cyberzoo square** (`conf/cyberzoo.xml`, 4 agents, swarm RMSE and NEES)", "",
            "| scheme | RMSE [m] sim | RMSE [m] flown | NEES sim | flow updates / agent | flow frames dropped / agent |",
            "|---|---|---|---|---|---|"]
    for name, rm, ne, flown, fc, *_ in rows["cyberzoo"]:
        fa, fd = (f"{fc[0]:.0f}", f"{fc[1]:.1f}") if fc else ("-", "-")
        out.append(f"| {name} | {fmt(rm)} | {flown:.2f} | {fmt(ne)} | {fa} | {fd} |")
    order = sorted(rows["cyberzoo"], key=lambda r: -r[1][0])
    out += ["", "Ordering by mean RMSE (worst first), simulated: " + " > ".join(r[0] for r in order) +
            "; flown: no ranging > simple > CU > CI-CU.", ""]
    out += ["**Small greenhouse** (`conf/greenhouse_small.xml`; the worker, agent 3, and the relays, agents 0-2)", "",
            "| scheme | worker RMSE [m] sim | worker RMSE [m] flown | worker NEES sim | relays RMSE [m] sim | relays NEES sim |",
            "|---|---|---|---|---|---|"]
    for name, rm, ne, flown, rrm, rne, *_ in rows["greenhouse"]:
        fl = f"≈{flown:.2f}" if flown is not None else "comparable"
        out.append(f"| {name} | {fmt(rm)} | {fl} | {fmt(ne)} | {fmt(rrm)} | {fmt(rne)} |")
    out += ["", "**One agent on the default rectangle** (`conf/parameters.xml`, `agents=1`, limited coverage)", "",
            "| flow | RMSE [m] | NEES | flow updates | flow frames dropped |", "|---|---|---|---|---|"]
    for flow, rm, ne, fc in rows["rectangle"]:
        fa, fd = (f"{fc[0]:.0f}", f"{fc[1]:.1f}") if fc else ("-", "-")
        out.append(f"| {flow} | {fmt(rm)} | {fmt(ne)} | {fa} | {fd} |")
    return "\n".join(out)


def write_doc(md, begin=BEGIN, end=END):
    with open(DOC) as f:
        text = f.read()
    if begin not in text or end not in text:
        sys.exit(f"flown_tests.py: {DOC} lacks the result markers {begin} ... {end}")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    tmp = DOC + ".tmp"
    with open(tmp, "w") as f:
        f.write(head + begin + "\n" + md + "\n" + end + tail)
    os.replace(tmp, DOC)


def plot(rows, n_seeds, png=PNG):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    names = [r[0] for r in rows["cyberzoo"]]
    x = list(range(len(names)))
    w = 0.38

    def bars(ax, sim, flown, title, ylabel):
        ax.bar([i - w / 2 for i in x], [s[0] for s in sim], w, yerr=[s[1] for s in sim], capsize=3,
               color="#4c72b0", label=f"simulated (mean, {n_seeds} seeds)")
        fx = [i + w / 2 for i, f in zip(x, flown) if f is not None]
        fv = [f for f in flown if f is not None]
        if fv:
            ax.bar(fx, fv, w, color="#dd8452", label="flown (thesis)")
        ax.set_xticks(x)
        ax.set_xticklabels(names)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)

    bars(axes[0], [r[1] for r in rows["cyberzoo"]], [r[3] for r in rows["cyberzoo"]], "Cyberzoo square: RMSE",
         "RMSE [m]")
    axes[0].legend(fontsize=8)
    bars(axes[1], [r[2] for r in rows["cyberzoo"]], [None] * 4, "Cyberzoo square: NEES", "mean NEES")
    axes[1].axhline(2.0, color="k", lw=0.8, ls="--")
    bars(axes[2], [r[1] for r in rows["greenhouse"]], [r[3] for r in rows["greenhouse"]],
         "Small greenhouse: worker RMSE", "RMSE [m]")
    fig.tight_layout()
    tmp = png + ".tmp.png"
    fig.savefig(tmp, dpi=120)
    os.replace(tmp, png)


if __name__ == "__main__":
    main()
