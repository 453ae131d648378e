"""Markdown digest of a sweep's stats.csv (written by plot_sweep.py), for docs/results.md.

  summarize.py DIR/stats.csv
"""
import sys

import numpy as np
import pandas as pd

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from plot_sweep import SCHEME_LABEL, nearest, nees_band  # noqa: E402


def main(path):
    st = pd.read_csv(path, dtype={"scheme": str, "coverage": str})
    f_all = sorted(st.ranging_hz.unique())
    fs = [nearest(f_all, f) for f in (2, 10, 20)]
    ns = [n for n in (2, 4, 8) if n in set(st.agents)]
    m = int(st.runs.min())
    lo, hi = nees_band(m)
    print(f"Per grid point: {m} runs; NEES 95 % band for M = {m}: [{lo:.2f}, {hi:.2f}]\n")
    for cov in sorted(st.coverage.unique()):
        sc = st[st.coverage == cov]
        base = sc[sc.agents == 1]["median"].median()
        print(f"### {cov} coverage (n = 1 baseline: median RMSE {base:.3f} m, mean NEES {sc[sc.agents == 1].nees_mean.mean():.2f})\n")
        cols = [f"n={n}, f={f:.3g}" for n in ns for f in fs]
        print("| scheme | quantity | " + " | ".join(cols) + " |")
        print("|---|---|" + "---|" * len(cols))
        for sch in [s for s in ("simple", "cu", "cicu", "default", "-") if s in set(sc.scheme)]:
            d = sc[sc.scheme == sch].set_index(["agents", "ranging_hz"])
            b = sc[(sc.scheme == sch) & (sc.agents == 1)].set_index("ranging_hz")["median"]
            med = [d.loc[(n, f), "median"] if (n, f) in d.index else np.nan for n in ns for f in fs]
            imp = [100 * (b[f] - d.loc[(n, f), "median"]) / b[f] if (n, f) in d.index and f in b.index else np.nan
                   for n in ns for f in fs]
            nees = [d.loc[(n, f), "nees_mean"] if (n, f) in d.index else np.nan for n in ns for f in fs]
            label = SCHEME_LABEL.get(sch, sch)
            print(f"| {label} | median RMSE [m] | " + " | ".join(f"{v:.3f}" for v in med) + " |")
            print(f"| {label} | vs n = 1 [%] | " + " | ".join(f"{v:+.0f}" for v in imp) + " |")
            print(f"| {label} | mean NEES | " + " | ".join(f"{v:.2f}" for v in nees) + " |")
        print()
        print("| scheme | best median RMSE [m] (n, f) | grid points with n > 1 inside the NEES band | mean NEES over n > 1 |")
        print("|---|---|---|---|")
        for sch in [s for s in ("simple", "cu", "cicu", "default", "-") if s in set(sc.scheme)]:
            d = sc[(sc.scheme == sch) & (sc.agents > 1)]
            if d.empty:
                continue
            best = d.loc[d["median"].idxmin()]
            inside = ((d.nees_mean >= lo) & (d.nees_mean <= hi)).mean() * 100
            print(f"| {SCHEME_LABEL.get(sch, sch)} | {best['median']:.3f} ({int(best.agents)}, {best.ranging_hz:.3g} Hz) | "
                  f"{inside:.0f} % | {d.nees_mean.mean():.2f} |")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
