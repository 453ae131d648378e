#!/usr/bin/env python3
"""Figure of one real-flight replay or twin run (issue 19; docs/real_flights.md).

  plot_real_flight.py --log RUN.csv --out FIG.png [--title TEXT]

Reads the --log CSV of ./swarmulator --real-flight DIR (or --twin DIR) and draws: the estimate against the
truth in the plane (airborne part), and x and y error over time with the filter's 2-sigma band (from
pxx, pyy), airborne marked. A log that cannot be read or lacks a column exits 2.
"""
import argparse
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

NEED = ["t_s", "airborne", "true_x_m", "true_y_m", "est_x_m", "est_y_m", "pxx_m2", "pyy_m2"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--log", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    try:
        d = pd.read_csv(a.log)
    except Exception as e:  # noqa: BLE001
        print(f"plot_real_flight: {a.log}: {e}", file=sys.stderr)
        sys.exit(2)
    miss = [c for c in NEED if c not in d.columns]
    if miss or d.empty:
        print(f"plot_real_flight: {a.log}: missing columns {miss} or no rows", file=sys.stderr)
        sys.exit(2)
    air = d["airborne"] == 1
    fig = plt.figure(figsize=(12, 7))
    ax0 = fig.add_subplot(1, 2, 1)
    ax0.plot(d.loc[air, "true_x_m"], d.loc[air, "true_y_m"], "k-", lw=1, label="truth (Vicon, at the tag)")
    ax0.plot(d.loc[air, "est_x_m"], d.loc[air, "est_y_m"], "r-", lw=0.7, label="EKF estimate")
    ax0.set_aspect("equal")
    ax0.set_xlabel("x [m]")
    ax0.set_ylabel("y [m]")
    ax0.legend(fontsize=8)
    e = np.hypot(d["true_x_m"] - d["est_x_m"], d["true_y_m"] - d["est_y_m"])
    rmse = float(np.sqrt(np.mean(e[air] ** 2)))
    for k, (c, pc) in enumerate((("x", "pxx_m2"), ("y", "pyy_m2"))):
        ax = fig.add_subplot(2, 2, 2 + 2 * k)
        err = d[f"true_{c}_m"] - d[f"est_{c}_m"]
        s2 = 2 * np.sqrt(d[pc])
        ax.fill_between(d["t_s"], -s2, s2, color="0.8", label="±2σ (filter)")
        ax.plot(d["t_s"], err, "b-", lw=0.6, label=f"error {c}")
        ax.set_ylabel(f"{c} error [m]")
        ax.set_ylim(-1, 1)
        lo = d.loc[air, "t_s"]
        if not lo.empty:
            ax.axvspan(d["t_s"].iloc[0], lo.iloc[0], color="y", alpha=0.2)
            ax.axvspan(lo.iloc[-1], d["t_s"].iloc[-1], color="y", alpha=0.2, label="not airborne (not scored)")
        ax.legend(fontsize=7, loc="upper right")
    ax.set_xlabel("t [s]")
    fig.suptitle((a.title + "  " if a.title else "") + f"horizontal RMSE airborne {rmse:.3f} m; data: UTIL (Zhao et al., IJRR 2024)")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
