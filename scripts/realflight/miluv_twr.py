#!/usr/bin/env python3
"""MILUV peer ranging against the simulator's TWR law (issue 19, docs/real_flights.md "MILUV").

  miluv_twr.py --data DIR/miluv-rangedev-20240203 --out OUTDIR [--sigma-twr 0.16]

Reads ranges.csv (Shalaby et al., "MILUV", IJRR 2025: 3 flying quadrotors, 2 DW1000 tags each, 6 anchors,
double-sided TWR) and compares the calibrated range error err_m = range_m - gt_range_m, drone-to-drone
('inter-robot') and tag-to-anchor, with the simulator's TWR law: N(0, sigma_twr_m^2) (SPEC 3.5; the channel's
LOS law is the same Gaussian). Writes OUTDIR/miluv_twr.json, OUTDIR/miluv_twr.md (quantiles, KS against the
law, KS against a Gaussian of the data's own median and MAD-sigma, and a Student-t fit) and miluv_twr.png.
Bad input exits 2.
"""
import argparse
import json
import os
import sys

import numpy as np
from scipy import stats

Q = [0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--sigma-twr", type=float, default=0.16)
    a = ap.parse_args()
    path = os.path.join(a.data, "ranges.csv")
    try:
        import pandas as pd
        d = pd.read_csv(path)
        for c in ("kind", "err_m", "range_m", "gt_range_m"):
            if c not in d.columns:
                raise ValueError(f"column {c} missing")
    except Exception as e:  # noqa: BLE001
        print(f"miluv_twr: {path}: {e}", file=sys.stderr)
        sys.exit(2)
    os.makedirs(a.out, exist_ok=True)
    res = {"sigma_twr_m": a.sigma_twr, "kinds": {}}
    lines = [f"MILUV calibrated TWR range error vs the simulator's law N(0, {a.sigma_twr}^2)", "",
             "| kind | n | " + " | ".join(f"q{int(q*100)}" for q in Q) + " | MAD-σ | std | KS vs law | KS vs N(med, MAD-σ) | Student-t (loc, scale, dof) | KS vs t | law q95 |",
             "|---|---|" + "---|" * len(Q) + "---|---|---|---|---|---|---|"]
    for kind in ("inter-robot", "tag-anchor"):
        e = d.loc[d["kind"] == kind, "err_m"].to_numpy(float)
        if e.size < 20:
            print(f"miluv_twr: {path}: only {e.size} rows of kind {kind}", file=sys.stderr)
            sys.exit(2)
        med = float(np.median(e))
        mad = float(1.4826 * np.median(np.abs(e - med)))
        ks_law = stats.kstest(e, "norm", args=(0.0, a.sigma_twr))
        ks_mad = stats.kstest(e, "norm", args=(med, mad))
        dof, loc, scale = stats.t.fit(e)
        ks_t = stats.kstest(e, "t", args=(dof, loc, scale))
        qs = np.quantile(e, Q)
        res["kinds"][kind] = {"n": int(e.size), "quantiles": dict(zip([str(q) for q in Q], qs.tolist())), "median_m": med,
                              "mad_sigma_m": mad, "std_m": float(e.std()), "ks_vs_law": float(ks_law.statistic),
                              "ks_vs_law_p": float(ks_law.pvalue), "ks_vs_gauss_mad": float(ks_mad.statistic),
                              "t_fit": [float(loc), float(scale), float(dof)], "ks_vs_t": float(ks_t.statistic),
                              "frac_abs_gt_0p3": float(np.mean(np.abs(e) > 0.3)),
                              "law_frac_abs_gt_0p3": float(2 * stats.norm.sf(0.3 / a.sigma_twr))}
        lines.append(f"| {kind} | {e.size} | " + " | ".join(f"{v:+.3f}" for v in qs) +
                     f" | {mad:.3f} | {e.std():.3f} | {ks_law.statistic:.3f} | {ks_mad.statistic:.3f} | "
                     f"{loc:+.3f}, {scale:.3f}, {dof:.2f} | {ks_t.statistic:.3f} | {stats.norm.ppf(0.95, 0, a.sigma_twr):+.3f} |")
    with open(os.path.join(a.out, "miluv_twr.json"), "w") as f:
        json.dump(res, f, indent=1)
    with open(os.path.join(a.out, "miluv_twr.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        x = np.linspace(-0.8, 0.8, 400)
        for i, kind in enumerate(("inter-robot", "tag-anchor")):
            e = np.sort(d.loc[d["kind"] == kind, "err_m"].to_numpy(float))
            ax[i].plot(e, np.arange(1, e.size + 1) / e.size, label=f"MILUV {kind} (n={e.size})")
            ax[i].plot(x, stats.norm.cdf(x, 0, a.sigma_twr), ls="--", label=f"simulator N(0, {a.sigma_twr}²)")
            loc, scale, dof = res["kinds"][kind]["t_fit"]
            ax[i].plot(x, stats.t.cdf(x, dof, loc, scale), ls=":", label=f"Student-t fit (dof {dof:.1f})")
            ax[i].set_xlim(-0.8, 0.8)
            ax[i].set_xlabel("range error [m]")
            ax[i].set_ylabel("CDF")
            ax[i].legend(fontsize=7)
        fig.suptitle("MILUV TWR (Shalaby et al., IJRR 2025) vs the simulator's TWR law")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "miluv_twr.png"), dpi=110)
    except ImportError:
        print("miluv_twr: matplotlib missing, no figure", file=sys.stderr)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
