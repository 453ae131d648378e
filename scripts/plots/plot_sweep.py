"""Figures of a sweep table (SPEC 2, 6; docs/results.md).

  plot_sweep.py --in results.csv --out DIR [--formats png,pdf]

Reads a results table of scripts/sweep.sh with the columns agents and
ranging_hz (scheme and coverage optional: a missing one counts as one value)
and writes, as PNG and PDF:

  rmse_surface            median RMSE over (n, f), one 3-D panel per scheme and coverage
  rmse_vs_n_<coverage>    median RMSE vs n at f = 2, 10, 20 Hz, bands: the median's 95 % interval,
                          schemes on one axis
  rmse_vs_f_<coverage>    median RMSE vs f at n = 2, 4, 6, 8, bands as above
  nees_vs_f_<coverage>    mean NEES vs f, one line per n, one panel per scheme, with 2 and the
                          95 % chi-square band of M runs (SPEC 6)
                          (no _<coverage> suffix for a table without a coverage column)
  improvement             % improvement of the median RMSE over the n = 1 baseline, per scheme and coverage
  rmse_over_bound         (tables with the oracle columns) median of each run's RMSE / PCRB over (n, f),
                          per scheme and coverage: how much each scheme leaves on the table

When the table has the oracle columns (runs with oracle=on, SPEC 5.1), every figure
also shows the oracle (the centralised EKF beside the run, on the same measurements)
and the bound (PCRB), one curve or panel per coverage: they depend on the scheme
only through the trajectory flown, so they are taken from the CI-CU runs (else from
the first scheme in SCHEME_ORDER that has them), and the labels say which.

plus stats.csv (per grid point: runs, median, 25 and 75 % RMSE, the median's 95 % bootstrap
interval ci_lo, ci_hi (scripts/stats/intervals.py, percentile method; none for a point with one
run), mean NEES; with the oracle columns also the oracle's and the bound's median, quartiles and
interval, the oracle's
mean NEES and the medians of each run's RMSE / oracle RMSE and RMSE / bound) and
figures.json (every figure with its panels' titles, axis labels and curves). Rows whose
status is not ok (diverged runs) are counted and left out; a table that cannot be
read or lacks a column exits with status 2.
Slices ask for the nearest value present in the table and say which one they used.
"""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "stats"))
from intervals import median_interval_percentile  # noqa: E402

SCHEME_ORDER = ["simple", "cu", "cicu", "pairwise", "central", "default"]
SCHEME_LABEL = {"simple": "simple", "cu": "CU", "cicu": "CI-CU", "pairwise": "pairwise", "central": "central",
                "default": "default scheme", "-": "one scheme"}
# The colours of scripts/plots/plot_optimum.py, so that both figure sets read alike.
SCHEME_COLOR = {"simple": "tab:red", "cu": "tab:orange", "cicu": "tab:blue", "pairwise": "tab:brown", "central": "black"}
# The reference curves (SPEC 5.1): the oracle beside the runs and the PCRB.
REF_STYLE = {"oracle": ("tab:green", "--"), "bound": ("tab:purple", ":")}
ORACLE_COLUMNS = ["oracle_rmse_m", "oracle_nees", "oracle_rejected", "bound_m", "rmse_over_bound"]
# Whose runs the oracle and the bound are taken from: CI-CU first (as plot_optimum.py), else the first scheme present.
REF_SOURCE_ORDER = ["cicu"] + SCHEME_ORDER
COVERAGE_LABEL = {"full": "full coverage", "limited": "limited coverage", "-": "one coverage"}
F_SLICES = [2, 10, 20]
N_SLICES = [2, 4, 6, 8]


def chi2_cdf_even(x, k):
    """P(X <= x) for X ~ chi-square with an even number k of degrees of freedom (closed form)."""
    if x <= 0:
        return 0.0
    h = x / 2.0
    term, s = 1.0, 1.0
    for i in range(1, k // 2):
        term *= h / i
        s += term
    return 1.0 - math.exp(-h) * s


def chi2_quantile_even(p, k):
    lo, hi = 0.0, max(10.0, 10.0 * k)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if chi2_cdf_even(mid, k) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def nees_band(m):
    """95 % band of the mean of M NEES values of a consistent 2-D filter: chi2(2M)/M (SPEC 6)."""
    return chi2_quantile_even(0.025, 2 * m) / m, chi2_quantile_even(0.975, 2 * m) / m


def fail(msg):
    """Bad input: one line, exit status 2 (as every tool of the project)."""
    print(f"plot_sweep: {msg}", file=sys.stderr)
    sys.exit(2)


def load(path):
    try:
        df = pd.read_csv(path, dtype={"scheme": str, "coverage": str, "trace_hash": str, "status": str})
    except (OSError, ValueError) as e:
        fail(f"{path}: cannot read the table ({e})")
    for c in ("agents", "ranging_hz", "rmse_m", "nees"):
        if c not in df.columns:
            fail(f"{path} has no column '{c}' (expected a sweep over agents and ranging_hz)")
    if "status" in df.columns:  # diverged runs have no result: counted, not plotted
        bad = df[df.status != "ok"]
        if len(bad):
            print(f"plot_sweep: {len(bad)} of {len(df)} runs did not finish with a result (status "
                  f"{', '.join(sorted(set(bad.status.astype(str))))}); plotting the others", file=sys.stderr)
        df = df[df.status == "ok"].copy()
    for c in ("scheme", "coverage"):
        if c not in df.columns:
            df[c] = "-"
    for c in ORACLE_COLUMNS:  # empty (NaN) for the runs with oracle=off
        if c in df.columns:
            df[c] = pd.to_numeric(df[c], errors="coerce")
    df["agents"] = df["agents"].astype(int)
    df["ranging_hz"] = df["ranging_hz"].astype(float)
    return df


def ordered(values, order):
    vals = list(dict.fromkeys(values))
    return sorted(vals, key=lambda v: (order.index(v) if v in order else len(order), v))


def has_oracle(df):
    return all(c in df.columns for c in ORACLE_COLUMNS) and df["oracle_rmse_m"].notna().any()


def median_ci(g, col, prefix):
    """The median's 95 % bootstrap interval per grid point, as columns <prefix>ci_lo and <prefix>ci_hi."""
    ci = g[col].apply(lambda v: median_interval_percentile(v.dropna().values))
    return {f"{prefix}ci_lo": ci.map(lambda t: t[0]), f"{prefix}ci_hi": ci.map(lambda t: t[1])}


def stats(df):
    g = df.groupby(["scheme", "coverage", "agents", "ranging_hz"])
    s = g["rmse_m"].agg(runs="count", median="median", q25=lambda v: v.quantile(0.25), q75=lambda v: v.quantile(0.75))
    for k, v in median_ci(g, "rmse_m", "").items():
        s[k] = v
    s["nees_mean"] = g["nees"].mean()
    s["rejected_mean"] = g["rejected_updates"].mean() if "rejected_updates" in df.columns else np.nan
    if has_oracle(df):  # the reference beside each scheme's own runs (only the runs with oracle=on count)
        d = df.assign(over_oracle=df.rmse_m / df.oracle_rmse_m)
        g = d.groupby(["scheme", "coverage", "agents", "ranging_hz"])
        s["oracle_runs"] = g["oracle_rmse_m"].count()
        for name, col in (("oracle", "oracle_rmse_m"), ("bound", "bound_m")):
            s[f"{name}_median"] = g[col].median()
            s[f"{name}_q25"] = g[col].quantile(0.25)
            s[f"{name}_q75"] = g[col].quantile(0.75)
            for k, v in median_ci(g, col, f"{name}_").items():
                s[k] = v
        s["oracle_nees_mean"] = g["oracle_nees"].mean()
        s["oracle_rejected_mean"] = g["oracle_rejected"].mean()
        s["over_oracle_median"] = g["over_oracle"].median()  # median of each run's RMSE / oracle RMSE
        s["over_bound_median"] = g["rmse_over_bound"].median()  # median of each run's RMSE / bound
    return s.reset_index()


def reference_source(st, schemes):
    """The scheme whose runs give the oracle and bound curves, or None for a table without them."""
    if "oracle_runs" not in st.columns:
        return None
    for s in ordered(list(REF_SOURCE_ORDER) + list(schemes), REF_SOURCE_ORDER):
        if s in schemes and st[st.scheme == s]["oracle_runs"].sum() > 0:
            return s
    return None


def series(st, schemes):
    """Every curve of the figures: (key, label, frame with coverage, agents, ranging_hz, runs, median, q25, q75,
    nees_mean): one per scheme, then the oracle and the bound when the table has them."""
    out = [(s, scheme_label(s), st[st.scheme == s]) for s in schemes]
    src = reference_source(st, schemes)
    if src is not None:
        d = st[(st.scheme == src) & (st.oracle_runs > 0)]
        keep = ["coverage", "agents", "ranging_hz"]
        oracle = d[keep].assign(runs=d.oracle_runs, median=d.oracle_median, q25=d.oracle_q25, q75=d.oracle_q75,
                                ci_lo=d.oracle_ci_lo, ci_hi=d.oracle_ci_hi, nees_mean=d.oracle_nees_mean)
        bound = d[keep].assign(runs=d.oracle_runs, median=d.bound_median, q25=d.bound_q25, q75=d.bound_q75,
                               ci_lo=d.bound_ci_lo, ci_hi=d.bound_ci_hi, nees_mean=np.nan)
        out.append(("oracle", f"oracle (beside {scheme_label(src)})", oracle))
        out.append(("bound", f"PCRB (beside {scheme_label(src)})", bound))
    return out


def nearest(values, target):
    values = np.asarray(sorted(set(values)))
    return float(values[np.argmin(np.abs(values - target))])


class Figures:
    def __init__(self, out, formats):
        self.out, self.formats, self.manifest = out, formats, []

    def save(self, fig, name):
        panels = []
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>":
                continue
            curves = [lb for lb in ax.get_legend_handles_labels()[1] if not lb.startswith("_")]
            panels.append({"title": ax.get_title(), "xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(),
                           "zlabel": ax.get_zlabel() if hasattr(ax, "get_zlabel") else "", "curves": curves})
        files = []
        for ext in self.formats:
            path = os.path.join(self.out, f"{name}.{ext}")
            # No creation date in the PDF: the same table gives byte-identical files.
            fig.savefig(path, dpi=130, metadata={"CreationDate": None} if ext == "pdf" else None)
            files.append(os.path.basename(path))
        title = fig._suptitle.get_text() if fig._suptitle is not None else ""
        self.manifest.append({"name": name, "title": title, "files": files, "panels": panels})
        plt.close(fig)


def scheme_label(s):
    return SCHEME_LABEL.get(s, s)


def cov_suffix(c):
    """File-name suffix of a coverage ('' for a table without a coverage column)."""
    return "" if c == "-" else f"_{c}"


def cov_label(c):
    return COVERAGE_LABEL.get(c, c)


def plot_surfaces(curves, coverages, figs, runs_text):
    fig = plt.figure(figsize=(4.6 * len(curves), 4.2 * len(coverages)))
    for i, cov in enumerate(coverages):
        zs = pd.concat([d[d.coverage == cov]["median"] for _, _, d in curves])
        zmax, zmin = zs.max(), zs.min()
        logz = wide(zmin, zmax)
        for j, (_, label, dall) in enumerate(curves):
            ax = fig.add_subplot(len(coverages), len(curves), i * len(curves) + j + 1, projection="3d")
            d = dall[dall.coverage == cov]
            if d.empty:
                ax.set_title(f"{label}, {cov_label(cov)}: no runs")
                continue
            piv = d.pivot(index="agents", columns="ranging_hz", values="median")
            f, n = np.meshgrid(piv.columns.values, piv.index.values)
            if logz:  # 3-D axes have no log scale: plot log10 and label the ticks in metres
                z, lo, hi = np.log10(piv.values), math.floor(math.log10(zmin)), math.ceil(math.log10(zmax))
                ax.plot_surface(n, f, z, cmap="viridis", vmin=lo, vmax=hi, edgecolor="k", linewidth=0.2)
                ax.set_zlim(lo, hi)
                ax.set_zticks(range(lo, hi + 1))
                ax.set_zticklabels([f"{10.0 ** k:g}" for k in range(lo, hi + 1)])
                ax.set_zlabel("median RMSE [m] (log)")
            else:
                ax.plot_surface(n, f, piv.values, cmap="viridis", vmin=0, vmax=zmax, edgecolor="k", linewidth=0.2)
                ax.set_zlim(0, zmax * 1.05)
                ax.set_zlabel("median RMSE [m]")
            ax.set_xlabel("agents n")
            ax.set_ylabel("ranging rate f [Hz]")
            ax.set_title(f"{label}, {cov_label(cov)}")
            ax.view_init(elev=25, azim=-135)
    fig.suptitle(f"Median position RMSE over swarm size and ranging rate ({runs_text})")
    # The suptitle sits above the first row's panel titles (top = 1 - its height in figure units).
    fig.subplots_adjust(left=0.02, right=0.96, bottom=0.04, top=1 - 1.0 / fig.get_figheight(), wspace=0.12, hspace=0.15)
    figs.save(fig, "rmse_surface")


def wide(lo, hi):
    """Values spanning more than a factor 20 are shown on a log scale."""
    return lo > 0 and hi / lo > 20


def band_plot(ax, x, d, key, label):
    """A scheme: its median with the band of the median's 95 % interval; the oracle: dashed, lighter band; the
    bound: a dotted median."""
    c, ls = REF_STYLE.get(key, (SCHEME_COLOR.get(key), "-"))
    ax.plot(x, d["median"], marker="o" if key not in REF_STYLE else None, ms=3, color=c, ls=ls,
            lw=1.8 if key in REF_STYLE else 1.5, label=label)
    if key != "bound":
        ax.fill_between(x, d["ci_lo"], d["ci_hi"], color=c, alpha=0.1 if key in REF_STYLE else 0.2, linewidth=0)


def plot_slices(curves, coverages, figs, runs_text):
    allst = pd.concat([d for _, _, d in curves])
    f_all = sorted(allst.ranging_hz.unique())
    n_all = sorted(allst.agents.unique())
    for cov in coverages:
        sc = allst[allst.coverage == cov]
        lo_v = np.nanmin([sc["ci_lo"].min(), sc["median"].min()])  # the bound has no band drawn: its median counts
        hi_v = np.nanmax([sc["ci_hi"].max(), sc["median"].max()])
        logy = wide(lo_v, hi_v)
        ylim = (lo_v / 1.3, hi_v * 1.3) if logy else (0, hi_v * 1.08)
        fig, axes = plt.subplots(1, len(F_SLICES), figsize=(4.3 * len(F_SLICES), 3.8), sharey=True, squeeze=False)
        for ax, ft in zip(axes[0], F_SLICES):
            f = nearest(f_all, ft)
            for key, label, dall in curves:
                d = dall[(dall.coverage == cov) & (dall.ranging_hz == f)].sort_values("agents")
                if not d.empty:
                    band_plot(ax, d.agents, d, key, label)
            ax.set_title(f"f = {f:.3g} Hz" + ("" if abs(f - ft) < 1e-9 else f" (nearest to {ft} Hz)"))
            ax.set_xlabel("agents n")
            ax.set_xticks(n_all)
            ax.set_yscale("log" if logy else "linear")
            ax.set_ylim(*ylim)
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel("RMSE [m] (median, 95 % interval)")
        axes[0][0].legend(fontsize=7 if len(curves) > 4 else None)
        fig.suptitle(f"RMSE vs swarm size, {cov_label(cov)} ({runs_text})")
        fig.tight_layout()
        figs.save(fig, f"rmse_vs_n" + cov_suffix(cov))

        fig, axes = plt.subplots(1, len(N_SLICES), figsize=(4.0 * len(N_SLICES), 3.8), sharey=True, squeeze=False)
        for ax, nt in zip(axes[0], N_SLICES):
            n = int(nearest(n_all, nt))
            for key, label, dall in curves:
                d = dall[(dall.coverage == cov) & (dall.agents == n)].sort_values("ranging_hz")
                if not d.empty:
                    band_plot(ax, d.ranging_hz, d, key, label)
            ax.set_title(f"n = {n}" + ("" if n == nt else f" (nearest to {nt})"))
            ax.set_xlabel("ranging rate f [Hz]")
            ax.set_yscale("log" if logy else "linear")
            ax.set_ylim(*ylim)
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel("RMSE [m] (median, 95 % interval)")
        axes[0][0].legend(fontsize=7 if len(curves) > 4 else None)
        fig.suptitle(f"RMSE vs inter-agent ranging rate, {cov_label(cov)} ({runs_text})")
        fig.tight_layout()
        figs.save(fig, f"rmse_vs_f" + cov_suffix(cov))


def plot_nees(curves, coverages, figs, runs_text):
    curves = [c for c in curves if c[0] != "bound"]  # the bound has no NEES; the oracle's is its own panel
    allst = pd.concat([d for _, _, d in curves])
    n_all = sorted(allst.agents.unique())
    cmap = plt.get_cmap("viridis")
    for cov in coverages:
        sc = allst[allst.coverage == cov]
        m = int(sc["runs"].min())
        lo, hi = nees_band(m)
        ymin = min(lo / 1.5, sc["nees_mean"].min() / 1.3)
        ymax = max(hi * 1.5, sc["nees_mean"].max() * 1.3)
        fig, axes = plt.subplots(1, len(curves), figsize=(4.4 * len(curves), 3.9), sharey=True, squeeze=False)
        for ax, (_, label, dall) in zip(axes[0], curves):
            ax.axhspan(lo, hi, color="0.85", label=f"95 % band, M = {m}: [{lo:.2f}, {hi:.2f}]")
            ax.axhline(2.0, color="k", lw=1, ls="--", label="2 (consistent)")
            for k, n in enumerate(n_all):
                d = dall[(dall.coverage == cov) & (dall.agents == n)].sort_values("ranging_hz")
                if not d.empty:
                    ax.plot(d.ranging_hz, d.nees_mean, marker="o", ms=2.5, color=cmap(k / max(1, len(n_all) - 1)), label=f"n = {n}")
            ax.set_title(label)
            ax.set_xlabel("ranging rate f [Hz]")
            ax.set_yscale("log")
            ax.set_ylim(ymin, ymax)
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel("mean NEES [-] (log)")
        axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
        fig.suptitle(f"Filter consistency: mean NEES over {m} seeds, {cov_label(cov)}")
        fig.tight_layout()
        figs.save(fig, f"nees_vs_f" + cov_suffix(cov))


def plot_improvement(curves, coverages, figs, runs_text):
    fig, axes = plt.subplots(len(coverages), len(curves), figsize=(4.4 * len(curves), 3.6 * len(coverages)), squeeze=False)
    rows = []
    for key, _, dall in curves:  # the oracle's and the bound's own n = 1 are their baselines
        for cov in coverages:
            d = dall[dall.coverage == cov]
            base = d[d.agents == 1].set_index("ranging_hz")["median"]
            for _, r in d[d.agents > 1].iterrows():
                if r.ranging_hz in base.index:
                    rows.append((key, cov, r.agents, r.ranging_hz, 100.0 * (base[r.ranging_hz] - r["median"]) / base[r.ranging_hz]))
    imp = pd.DataFrame(rows, columns=["scheme", "coverage", "agents", "ranging_hz", "pct"])
    lim = 100.0  # 100 % = no error left; worse than -100 % (more than doubled) saturates
    for i, cov in enumerate(coverages):
        for j, (key, label, _) in enumerate(curves):
            ax = axes[i][j]
            d = imp[(imp.scheme == key) & (imp.coverage == cov)]
            heat_panel(fig, ax, d, "pct", f"{label}, {cov_label(cov)}", "no n = 1 baseline or no n > 1",
                       dict(cmap="RdBu", vmin=-lim, vmax=lim), "{:.0f}", lambda v: abs(v) > 60,
                       dict(label="improvement over n = 1 [%]", extend="min"))
    fig.suptitle(f"Median RMSE improvement over the non-cooperative n = 1 baseline ({runs_text})")
    fig.tight_layout()
    figs.save(fig, "improvement")
    return imp


def plot_over_bound(st, schemes, coverages, figs, runs_text):
    """Median of each run's RMSE / PCRB per grid point (1 = nothing left to gain; log colour scale)."""
    from matplotlib.colors import LogNorm
    fig, axes = plt.subplots(len(coverages), len(schemes), figsize=(4.4 * len(schemes), 3.6 * len(coverages)), squeeze=False)
    d_all = st.dropna(subset=["over_bound_median"])
    d_all = d_all[d_all.over_bound_median > 0]
    hi = max(10.0, float(d_all.over_bound_median.max())) if not d_all.empty else 10.0
    norm = LogNorm(vmin=1.0 / 1.5, vmax=hi)
    for i, cov in enumerate(coverages):
        for j, sch in enumerate(schemes):
            ax = axes[i][j]
            d = d_all[(d_all.scheme == sch) & (d_all.coverage == cov)]
            heat_panel(fig, ax, d, "over_bound_median", f"{scheme_label(sch)}, {cov_label(cov)}",
                       "no runs with oracle=on", dict(cmap="magma_r", norm=norm), "{:.1f}",
                       lambda v: v > math.sqrt(hi), dict(label="median RMSE / PCRB [-] (log)"))
    fig.suptitle(f"Distance to the bound: median of each run's RMSE / PCRB ({runs_text})")
    fig.tight_layout()
    figs.save(fig, "rmse_over_bound")


def heat_panel(fig, ax, d, value, title, empty_text, mesh, fmt, dark, cbar):
    """One (f, n) map of column `value` of `d`: cells annotated with `fmt` (white where dark(v)) when
    the grid is small enough to read, `empty_text` when there is nothing to draw."""
    ax.set_title(title)
    ax.set_xlabel("ranging rate f [Hz]")
    ax.set_ylabel("agents n")
    if d.empty:
        ax.text(0.5, 0.5, empty_text, ha="center", va="center", transform=ax.transAxes)
        return
    piv = d.pivot(index="agents", columns="ranging_hz", values=value)
    f, n = piv.columns.values, piv.index.values
    im = ax.pcolormesh(edges(f), edges(n), piv.values, shading="flat", **mesh)
    ax.set_yticks(n)
    if piv.size <= 80:
        for (r, c), v in np.ndenumerate(piv.values):
            if np.isfinite(v):
                ax.text(f[c], n[r], fmt.format(v), ha="center", va="center", fontsize=6,
                        color="w" if dark(v) else "k")
    fig.colorbar(im, ax=ax, **cbar)


def edges(v):
    v = np.asarray(v, dtype=float)
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def main(argv):
    ap = argparse.ArgumentParser(prog="plot_sweep.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--in", dest="inp", required=True, help="results table of scripts/sweep.sh")
    ap.add_argument("--out", required=True, help="directory for the figures")
    ap.add_argument("--formats", default="png,pdf")
    a = ap.parse_args(argv)
    df = load(a.inp)
    if df.empty:
        raise SystemExit(f"plot_sweep: {a.inp} has no runs")
    os.makedirs(a.out, exist_ok=True)
    st = stats(df)
    schemes = ordered(st.scheme, SCHEME_ORDER)
    coverages = ordered(st.coverage, ["full", "limited"])
    seeds = df["seed"].nunique() if "seed" in df.columns else int(st.runs.min())
    runs_text = f"{len(df)} runs, {seeds} seeds per point"
    figs = Figures(a.out, [f.strip() for f in a.formats.split(",") if f.strip()])
    curves = series(st, schemes)
    plot_surfaces(curves, coverages, figs, runs_text)
    plot_slices(curves, coverages, figs, runs_text)
    plot_nees(curves, coverages, figs, runs_text)
    imp = plot_improvement(curves, coverages, figs, runs_text)
    if reference_source(st, schemes) is not None:
        plot_over_bound(st, schemes, coverages, figs, runs_text)
    st.to_csv(os.path.join(a.out, "stats.csv"), index=False, float_format="%.6g")
    imp.to_csv(os.path.join(a.out, "improvement.csv"), index=False, float_format="%.4g")
    with open(os.path.join(a.out, "figures.json"), "w") as f:
        src = reference_source(st, schemes)
        json.dump({"source": os.path.basename(a.inp), "runs": len(df), "reference_from": src, "figures": figs.manifest}, f,
                  indent=1)
    print(f"plot_sweep: {len(figs.manifest)} figures from {len(df)} runs -> {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
