#!/usr/bin/env python3
"""The reality gap of issue 19 (docs/real_flights.md): each UTIL flight replayed (--real-flight) and its
digital twin simulated (--twin) over many seeds, the same estimator and preferences on both sides.

  reality_gap.py --data DIR/util-flights --out OUTDIR [--seeds 100] [--jobs 2] [--conf conf/real_flights.xml]
                 [--set key=value ...] [--label NAME] [--calibration PATTERN]

Writes OUTDIR/gap_<label>.json (every figure of the tables), OUTDIR/gap_<label>.md (the tables) and the
figure OUTDIR/gap_<label>.png: per flight the residual CDF of the real flight vs the twin for each anchor
pair's pooled residuals, and the twin's RMSE over seeds against the real replay's.

Per flight and anchor pair: median, MAD-sigma, 95th percentile of |r| of the TDOA residual against the truth
(real) and of the simulated error (twin, pooled over seeds), and the two-sample KS statistic between them,
computed from each summary's 1..99 % quantiles (exact to the 1 % grid). The KS's null: each twin seed in the real
flight's place (its KS against the other seeds pooled), the median over pairs per seed, so the real value
reads against what a flight drawn from the twin's own model would score. Estimator: RMSE, 95th percentile
of |e|, NEES for the real replay and the twin (median and 95 % interval over seeds).
--calibration PATTERN: per flight --set err_tdoa_calibration_file=PATTERN with {flight} replaced by the flight's
folder name (e.g. conf/errors/calibration/{flight}.csv, written by scripts/channel/fit_persistent.py), on both sides
(the replay only validates it; the twin takes the constellation's fitted anchor offsets instead of drawing them). Those
offsets are fitted on the very flight: an in-sample comparison (docs/real_flights.md).
Data: UTIL (Zhao, Goudar, Qiao, Schoellig, IJRR 2024). Bad input exits 2.
"""
import argparse
import json
import os
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "experiments"))
from summary_run import summary_run  # noqa: E402

FLIGHTS = {"const3-tdoa2-obs-log1": [], "0426-traj15": ["--set", "real_height_m=1.5"]}
P = np.arange(1, 100) / 100.0


def run(binary, args):
    return summary_run(binary, args, who="reality_gap")


def cdf_from_quantiles(q, x):
    """The CDF at x of a distribution known by its 1..99 % quantiles q (linear between them)."""
    q = np.maximum.accumulate(np.asarray(q, float))
    return np.interp(x, q, P, left=0.0, right=1.0)


def ks(q_real, q_sims):
    grid = np.unique(np.concatenate([q_real] + list(q_sims)))
    f1 = cdf_from_quantiles(q_real, grid)
    f2 = np.mean([cdf_from_quantiles(q, grid) for q in q_sims], axis=0)
    return float(np.max(np.abs(f1 - f2)))


def self_ks(q_sims):
    """Each seed's KS against the pooled other seeds (leave one out): what the statistic reads when the
    'real' flight is itself a draw of the twin's model. One value per seed."""
    grid = np.unique(np.concatenate(list(q_sims)))
    f = np.array([cdf_from_quantiles(q, grid) for q in q_sims])
    total = f.sum(axis=0)
    n = len(q_sims)
    return [float(np.max(np.abs(f[i] - (total - f[i]) / (n - 1)))) for i in range(n)]


def pooled_quantiles(q_sims, probs=(0.5,)):
    grid = np.unique(np.concatenate(list(q_sims)))
    f = np.mean([cdf_from_quantiles(q, grid) for q in q_sims], axis=0)
    return [float(np.interp(p, f, grid)) for p in probs]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--conf", default="conf/real_flights.xml")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--label", default="off")
    ap.add_argument("--binary", default="./swarmulator")
    ap.add_argument("--calibration", default="", help="per-flight err_tdoa_calibration_file, {flight} = the folder name")
    a = ap.parse_args()
    if a.seeds < 1:
        print("reality_gap: --seeds must be >= 1", file=sys.stderr)
        sys.exit(2)
    if a.calibration and "{flight}" not in a.calibration:
        print(f"reality_gap: --calibration {a.calibration}: no {{flight}} in the pattern (one file per constellation)", file=sys.stderr)
        sys.exit(2)
    for f in FLIGHTS:
        if not os.path.isdir(os.path.join(a.data, f)):
            print(f"reality_gap: {a.data}/{f}: not a flight folder (unpack util-flights.tar.xz)", file=sys.stderr)
            sys.exit(2)
        if a.calibration and not os.path.isfile(a.calibration.replace("{flight}", f)):
            print(f"reality_gap: --calibration: {a.calibration.replace('{flight}', f)}: no such file", file=sys.stderr)
            sys.exit(2)
    os.makedirs(a.out, exist_ok=True)
    sets = [x for s in a.set for x in ("--set", s)]
    result = {"label": a.label, "sets": a.set, "conf": a.conf, "seeds": a.seeds, "calibration": a.calibration, "flights": {}}
    for name, extra in FLIGHTS.items():
        d = os.path.join(a.data, name)
        cal = ["--set", "err_tdoa_calibration_file=" + a.calibration.replace("{flight}", name)] if a.calibration else []
        base = ["--conf", a.conf] + extra + sets + cal
        real = run(a.binary, base + ["--real-flight", d])
        with ThreadPoolExecutor(a.jobs) as ex:
            twins = list(ex.map(lambda s: run(a.binary, base + ["--twin", d, "--seed", str(s)]), range(1, a.seeds + 1)))
        pairs = {}
        null = []  # per pair, each seed's leave-one-out KS (self_ks)
        for k, v in real["residual_per_pair"].items():
            qs = [t["residual_per_pair"][k]["quantiles_m"] for t in twins if k in t["residual_per_pair"]]
            if v["n"] < 20 or not qs:
                continue
            tm, t95 = pooled_quantiles(qs, (0.5,))[0], None
            pairs[k] = {"n_real": v["n"], "real_median_m": v["median_m"], "real_mad_sigma_m": v["mad_sigma_m"],
                        "real_p95_abs_m": v["p95_abs_m"], "twin_median_m": tm,
                        "twin_mad_sigma_m": float(np.median([t["residual_per_pair"][k]["mad_sigma_m"] for t in twins])),
                        "twin_p95_abs_m": float(np.median([t["residual_per_pair"][k]["p95_abs_m"] for t in twins])),
                        "ks": ks(v["quantiles_m"], qs), "real_q": v["quantiles_m"], "twin_q_seed1": qs[0]}
            if len(qs) == len(twins) and len(qs) > 1:
                null.append(self_ks(qs))
        # The same statistic with one twin seed in the real flight's place: the median over pairs per seed,
        # its median and 95 % range over seeds, and where the real flight's value falls among them.
        null_med = np.median(np.array(null), axis=0) if null else np.array([])
        real_ks = float(np.median([p["ks"] for p in pairs.values()])) if pairs else None
        rm = np.array([t["rmse_m"] for t in twins])
        ne = np.array([t["nees"] for t in twins])
        p95 = np.array([t["p95_err_m"] for t in twins])
        lo, hi = np.percentile(rm, [2.5, 97.5])
        # 95 % interval of the twin's mean RMSE (bootstrap over seeds)
        rng = np.random.default_rng(1)
        boot = [np.mean(rng.choice(rm, rm.size)) for _ in range(2000)]
        result["flights"][name] = {
            "real": {k: real[k] for k in ("rmse_m", "nees", "p95_err_m", "airborne_s", "tdoa_applied", "tdoa_rejected",
                                          "tdoa_impossible", "tdoa_before_takeoff", "wall_s")},
            "twin_rmse_mean_m": float(rm.mean()), "twin_rmse_mean_ci95": [float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))],
            "twin_rmse_median_m": float(np.median(rm)), "twin_rmse_2p5_97p5": [float(lo), float(hi)],
            "twin_nees_mean": float(ne.mean()), "twin_p95_err_median_m": float(np.median(p95)),
            "twin_over_real_rmse": float(rm.mean() / real["rmse_m"]),
            "median_pair_ks": real_ks,
            "self_median_pair_ks": float(np.median(null_med)) if null_med.size else None,
            "self_median_pair_ks_2p5_97p5": [float(x) for x in np.percentile(null_med, [2.5, 97.5])] if null_med.size else None,
            "self_ks_fraction_above_real": float(np.mean(null_med >= real_ks)) if null_med.size and real_ks is not None else None,
            "pairs": pairs, "twin_rmse_all": rm.tolist(),
        }
    with open(os.path.join(a.out, f"gap_{a.label}.json"), "w") as f:
        json.dump(result, f, indent=1)
    lines = [f"Reality gap, preferences `{a.conf}` {' '.join('--set ' + s for s in a.set)}, twin over {a.seeds} seeds" +
             (f", calibration `{a.calibration}` (fitted on the flight: in-sample)." if a.calibration else "."), ""]
    lines.append("| flight | real RMSE [m] | twin RMSE mean [95 % CI] | twin/real | real p95 ‖e‖ | twin p95 ‖e‖ (median) | real NEES | twin NEES | median pair KS "
                 "| one twin seed in the real one's place: median pair KS, median [95 % range] over seeds | seeds at or above the real |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, r in result["flights"].items():
        ci = r["twin_rmse_mean_ci95"]
        lines.append(f"| {name} | {r['real']['rmse_m']:.3f} | {r['twin_rmse_mean_m']:.3f} [{ci[0]:.3f}, {ci[1]:.3f}] | "
                     f"{r['twin_over_real_rmse']:.2f} | {r['real']['p95_err_m']:.3f} | {r['twin_p95_err_median_m']:.3f} | "
                     f"{r['real']['nees']:.1f} | {r['twin_nees_mean']:.2f} | {r['median_pair_ks']:.2f} | " +
                     (f"{r['self_median_pair_ks']:.2f} [{r['self_median_pair_ks_2p5_97p5'][0]:.2f}, "
                      f"{r['self_median_pair_ks_2p5_97p5'][1]:.2f}] | {r['self_ks_fraction_above_real']:.0%} |"
                      if r["self_median_pair_ks"] is not None else "- | - |"))
    for name, r in result["flights"].items():
        lines += ["", f"{name}: TDOA residual per anchor pair, real vs twin (m)", "",
                  "| pair | n real | median real / twin | MAD-σ real / twin | p95 abs real / twin | KS |", "|---|---|---|---|---|---|"]
        for k, p in sorted(r["pairs"].items(), key=lambda kv: -kv[1]["n_real"]):
            lines.append(f"| {k} | {p['n_real']} | {p['real_median_m']:+.3f} / {p['twin_median_m']:+.3f} | "
                         f"{p['real_mad_sigma_m']:.3f} / {p['twin_mad_sigma_m']:.3f} | {p['real_p95_abs_m']:.3f} / {p['twin_p95_abs_m']:.3f} | {p['ks']:.2f} |")
    with open(os.path.join(a.out, f"gap_{a.label}.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 2, figsize=(11, 8))
        for row, (name, r) in enumerate(result["flights"].items()):
            top = sorted(r["pairs"].items(), key=lambda kv: -kv[1]["n_real"])[:8]
            for k, p in top:
                l, = ax[row][0].plot(p["real_q"], P, lw=1.2, label=f"{k} KS {p['ks']:.2f}")
                ax[row][0].plot(p["twin_q_seed1"], P, lw=0.8, ls="--", color=l.get_color())
            ax[row][0].set_xlim(-1.0, 1.0)
            ax[row][0].set_xlabel("TDOA residual vs truth [m] (solid real, dashed twin seed 1)")
            ax[row][0].set_ylabel("CDF")
            ax[row][0].set_title(name)
            ax[row][0].legend(fontsize=6)
            ax[row][1].hist(r["twin_rmse_all"], bins=20, color="0.6", label=f"twin ({a.seeds} seeds)")
            ax[row][1].axvline(r["real"]["rmse_m"], color="r", label="real replay")
            ax[row][1].axvspan(0.75 * r["real"]["rmse_m"], 1.25 * r["real"]["rmse_m"], color="r", alpha=0.1, label="±25 %")
            ax[row][1].set_xlabel("horizontal RMSE airborne [m]")
            ax[row][1].legend(fontsize=7)
        fig.suptitle(f"Reality gap ({a.label}); data: UTIL (Zhao et al., IJRR 2024)")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, f"gap_{a.label}.png"), dpi=110)
    except ImportError:
        print("reality_gap: matplotlib missing, no figure", file=sys.stderr)
    print("\n".join(lines[:2 + 2 + len(result["flights"])]))


if __name__ == "__main__":
    main()
