#!/usr/bin/env python3
"""Fits the errors that persist (issue 20, SPEC 3.7) to the shared data and writes the preset.

  fit_persistent.py [--static TAR] [--flights TAR] [--out-dir DIR] [--calibration-only]

Data (../shared/data, README there; cite them where the results are used):
  * UTIL static dataset (W. Zhao, A. Goudar, X. Qiao, A. P. Schoellig, "UTIL: An
    Ultra-wideband Time-difference-of-arrival Indoor Localization Dataset", IJRR 2024):
    per placement the median and MAD of the error; the placement model
    (persistent_model.py) and its leave-one-placement-out validation;
  * two UTIL flights (util-flights.tar.xz): TDoA3 (0426-traj15) and TDoA2
    (const3-tdoa2-obs-log1) residuals against Vicon -> per-anchor offsets (least squares
    over the pair medians) and a variogram of the per-pair residuals against the tag's
    displacement -> nugget (noise), sill (link bias) and correlation length; the IMU
    against Vicon -> accelerometer noise, bias, bias walk (Allan deviation) and the slow
    horizontal acceleration error (attitude); the Flowdeck's counts against Vicon ->
    its scale and gyro-compensation factor; the ToF against Vicon -> its bias;
  * MILUV peer ranging (Shalaby et al., IJRR 2025): antenna-delay shares per radio.

Writes (into DIR, default the tree):
  conf/errors/measured.xml        the preset (fitted values + what the filter is told)
  conf/errors/calibration/<flight>.csv, <flight>_pairs.csv
                                  each flight's constellation calibration for its twin (err_tdoa_calibration_file):
                                  the per-anchor offsets fitted to that flight's pair medians, and with _pairs also
                                  each ordered pair's residual median (in-sample: docs/real_flights.md);
                                  --calibration-only writes these alone (needs only the flights tarball)
  docs/channel/persistent_report.md, docs/channel/lopo.csv, docs/channel/placements.csv
Deterministic: no random draws except a fixed-seed subsample for the variogram; rounded output.
"""
import argparse
import os
import sys
import tarfile
import tempfile

import numpy as np
import pandas as pd
from scipy import optimize, signal, stats
from scipy.spatial.transform import Rotation

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import persistent_model as pm  # noqa: E402

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DATA = os.path.join(REPO, "..", "shared", "data")
LEVER_M = np.array([-0.01245, 0.00127, 0.0908])  # UWB tag on the body (the UTIL scripts' value)
G = 9.81
MODEL_COUNTS_PER_RAD = 35.0 / 0.716736 / 0.1  # the simulator's and upstream mm_flow.c's PMW3901 model
UPSTREAM_OMEGA_FACTOR = 1.25                   # upstream mm_flow.c subtracts 1.25 x the gyro rate

# The flow's scale error is one value per deck: a frame's share of it is covered as if N frames
# (one second at 100 Hz) shared one draw, R + N E[x^2] (the rule of robust=nlos, docs/channel.md).
FLOW_SHARED_FRAMES = 100
# What the filter is told (chosen once, for every scenario and scheme; docs/errors.md says why).
FILTER = {
    "robust": "off",  # in flight 1.6 % of TDOA beyond 1 m (TDoA3): the told spread covers the body; cauchy was worse (docs)
    # iterated TDOA update: after a blind stretch one linear step along the hyperbola's gradient leaves the room
    # (docs/errors.md); 5 relinearisations take the metres of the overshoot (Gauss-Newton converges linearly
    # there, tests/estimator/test_ekf.cpp), at five times a TDOA update's cost
    "tdoa_iterations": 5,
    # the TDOA recovery rule (docs/errors.md, "The n = 2 lock-out, recovered"): k = the project's 5-sigma gate
    # (robust_gate_sigma's default, not scanned), after 5 rejected in a row (0.1 s at 50 Hz; measured, not derived)
    "tdoa_recover_sigma": 5,
    "tdoa_recover_after": 5,
}
EKF_HZ = 250  # conf/parameters.xml's ekf_hz: ekf_accel_model_mps2 is a white acceleration per EKF step


def unpack(tar, tmp):
    with tarfile.open(tar) as t:
        t.extractall(tmp, filter="data") if hasattr(tarfile, "data_filter") else t.extractall(tmp)


def mad(v):
    v = np.asarray(v)
    return float(1.4826 * np.median(np.abs(v - np.median(v))))


# --- flights: UWB ----------------------------------------------------------------------------

def flight_residuals(d):
    an = pd.read_csv(os.path.join(d, "anchors.csv")).set_index("id")
    gt = pd.read_csv(os.path.join(d, "gt_pose.csv"))
    td = pd.read_csv(os.path.join(d, "tdoa.csv"))
    rot = Rotation.from_quat(gt[["qx", "qy", "qz", "qw"]].to_numpy())
    p = gt[["x_m", "y_m", "z_m"]].to_numpy() + rot.apply(LEVER_M)
    P = np.column_stack([np.interp(td.t_s, gt.t_s, p[:, k]) for k in range(3)])
    A = an.loc[td.idA][["x_m", "y_m", "z_m"]].to_numpy()
    B = an.loc[td.idB][["x_m", "y_m", "z_m"]].to_numpy()
    # tdoa_m = |p - a_B| - |p - a_A| (util-flights.md, checked against the truth)
    r = td.tdoa_m.to_numpy() - (np.linalg.norm(P - B, axis=1) - np.linalg.norm(P - A, axis=1))
    ok = (P[:, 2] > 0.3) & (np.abs(td.tdoa_m.to_numpy()) <= np.linalg.norm(A - B, axis=1))  # airborne, possible
    out = td[ok].copy()
    out["r"] = r[ok]
    out["x"], out["y"], out["z"] = P[ok, 0], P[ok, 1], P[ok, 2]
    return out, int((~ok).sum())


def pair_medians(td, n=8):
    """Per ordered pair (idA, idB): its median residual, the row of o_B - o_A over the n anchor offsets, and the
    weight sqrt(count)."""
    g = td.groupby(["idA", "idB"]).r.agg(["count", "median"]).reset_index()
    A = np.zeros((len(g), n))
    for k, (a, b) in enumerate(zip(g.idA, g.idB)):
        A[k, int(b)] += 1
        A[k, int(a)] -= 1
    return g, A, g["median"].to_numpy(float), np.sqrt(g["count"].to_numpy(float))


def anchor_offsets(td):
    g, rows, med, wt = pair_medians(td)
    A = np.vstack([rows, np.ones((1, rows.shape[1]))])  # last row: offsets sum to zero (only differences are seen)
    y = np.append(med, 0.0)
    w = np.append(wt, 100.0)
    o, *_ = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)
    res = y[:-1] - A[:-1] @ o
    return o, float(np.std(o, ddof=1)), float(np.std(res, ddof=1)), len(g)


def sep_transfer(td, anchors, c0, c1, sep_min, sep_max):
    """Does the static LOS separation term hold in a flight? The pair medians regressed on the per-anchor
    offsets (nuisance) and beta times the term as the simulator applies it (+b(sep) for idA < idB, -b for
    idA > idB; persistent_errors.h): beta = 1 if the static term transfers, 0 if the flight shows none.
    Returns beta, its 95 % half-width and the number of pairs; None where offsets and term are not separable
    (a TDoA2 ring has as many pairs as anchors)."""
    g, X, med, w = pair_medians(td)
    b = np.zeros(len(g))
    for k, (a, bb) in enumerate(zip(g.idA, g.idB)):
        d = anchors.loc[int(bb), ["x_m", "y_m"]].to_numpy() - anchors.loc[int(a), ["x_m", "y_m"]].to_numpy()
        sep = min(max(float(np.hypot(*d)), sep_min), sep_max)
        b[k] = (c0 + c1 * sep) * (1.0 if a < bb else -1.0)
    X = np.column_stack([X[:, 1:], b])  # offsets relative to anchor 0: only differences are seen
    Xw, yw = X * w[:, None], med * w
    coef, _, rank, _ = np.linalg.lstsq(Xw, yw, rcond=None)
    dof = len(g) - X.shape[1]
    if rank < X.shape[1] or dof < 3:
        return None
    res = yw - Xw @ coef
    cov = (res @ res / dof) * np.linalg.inv(Xw.T @ Xw)
    return float(coef[-1]), float(stats.t.ppf(0.975, dof) * np.sqrt(cov[-1, -1])), len(g)


CALIBRATION_FLIGHTS = ("const3-tdoa2-obs-log1", "0426-traj15")


def write_calibration(out_dir, fd, flight):
    """The constellation's TDOA calibration from one flight, for its twin (err_tdoa_calibration_file,
    src/errors/persistent_errors.h): the per-anchor offsets of anchor_offsets() over all the flight's pairs, and
    (<flight>_pairs.csv) each ordered pair's median residual left after them. Both are fitted on the very flight
    the twin is compared with: an in-sample calibration. Anchors by their row in anchors.csv. Returns a summary."""
    d = os.path.join(fd, flight)
    ids = pd.read_csv(os.path.join(d, "anchors.csv")).id.astype(int).tolist()
    if ids != list(range(len(ids))):  # pair_medians() indexes offsets by id
        raise SystemExit(f"fit_persistent: {d}/anchors.csv: ids {ids} are not 0..n-1 in row order")
    td, _ = flight_residuals(d)
    g, rows, med, _ = pair_medians(td, len(ids))
    o, o_sd, res_sd, n_pairs = anchor_offsets(td)
    rank = int(np.linalg.matrix_rank(rows))
    res = med - rows @ o
    ring = n_pairs == len(ids)  # TDoA2: consecutive pairs only, one closure left (sum of medians around the ring)
    why = (f"{n_pairs} ordered pairs on a ring of {len(ids)} anchors: offsets and pair biases are not separable; the offsets "
           f"({rank} free differences) reproduce every pair median except the ring's closure" if ring else
           f"{n_pairs} ordered pairs over {len(ids)} anchors: {rank} free offset differences, {n_pairs - rank} residual dof")
    head = [f"# TDOA calibration of the constellation of {flight} (UTIL, Zhao et al., IJRR 2024), written by",
            "# scripts/channel/fit_persistent.py: per-anchor offsets (m, d_ab carries o_b - o_a, sum 0) fitted by weighted least",
            f"# squares to the flight's pair medians against Vicon (airborne, possible values). {why}.",
            "# Fitted on the very flight its twin is compared with (in-sample, docs/real_flights.md). Anchors: anchors.csv rows."]
    body = ["kind,a,b,offset_m"] + [f"anchor,{j},,{v:.5f}" for j, v in enumerate(o)]
    pairs = [f"pair,{int(a)},{int(b)},{r:.5f}" for a, b, r in zip(g.idA, g.idB, res)]
    out = os.path.join(out_dir, "conf", "errors", "calibration")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, f"{flight}.csv"), "w") as f:
        f.write("\n".join(head + [f"# numbers fitted on the flight: {rank} (the offsets' free differences)"] + body) + "\n")
    with open(os.path.join(out, f"{flight}_pairs.csv"), "w") as f:
        f.write("\n".join(head + [f"# with each ordered pair's residual median after the offsets: numbers fitted on the flight: "
                                   f"{n_pairs} (every pair median)"] + body + pairs) + "\n")
    return {"flight": flight, "pairs": n_pairs, "rank": rank, "offsets": o, "offset_sd": o_sd, "residual_sd": res_sd,
            "ring_closure_m": float(np.sum(med)) if ring else None}


def variogram(td, edges=(0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0)):
    """Robust variogram of the per-pair residual (its median removed) against the tag's displacement,
    pairs of samples of the same anchor pair more than 50 ms apart; fit nugget + sill (1 - exp(-(h/L)^2))."""
    edges = np.asarray(edges)
    td = td.copy()
    td["rc"] = td.r - td.groupby(["idA", "idB"]).r.transform("median")
    acc = [[] for _ in edges[:-1]]
    rng = np.random.default_rng(20)
    for _, g in td.groupby(["idA", "idB"]):
        if len(g) < 30:
            continue
        g = g.sort_values("t_s")
        t, X, v = g.t_s.to_numpy(), g[["x", "y", "z"]].to_numpy(), g.rc.to_numpy()
        i, j = rng.integers(0, len(g), 20000), rng.integers(0, len(g), 20000)
        m = (i != j) & (np.abs(t[i] - t[j]) > 0.05)
        i, j = i[m], j[m]
        h = np.linalg.norm(X[i] - X[j], axis=1)
        k = np.digitize(h, edges) - 1
        for kk in range(len(edges) - 1):
            acc[kk].append(v[i][k == kk] - v[j][k == kk])
    hs, gs = [], []
    for kk in range(len(edges) - 1):
        dv = np.concatenate(acc[kk])
        if len(dv) < 50:
            continue
        hs.append(0.5 * (edges[kk] + edges[kk + 1]))
        gs.append(mad(dv) ** 2 / 2)
    hs, gs = np.array(hs), np.array(gs)
    f = lambda p, h: p[0] ** 2 + p[1] ** 2 * (1 - np.exp(-(h / p[2]) ** 2))  # noqa: E731
    res = optimize.least_squares(lambda p: (f(p, hs) - gs) / gs, [0.1, 0.05, 0.5], bounds=([0, 0, 0.01], [1, 1, 10]))
    nugget, sill, ell = (float(v) for v in res.x)
    return {"h": hs, "gamma": gs, "nugget_m": nugget, "pair_bias_m": sill, "corr_m": ell}


# --- flights: IMU, flow, ToF -----------------------------------------------------------------

def imu_errors(d):
    imu = pd.read_csv(os.path.join(d, "imu.csv"))
    gt = pd.read_csv(os.path.join(d, "gt_pose.csv"))
    rest = imu[imu.t_s < 3.0]  # on the ground before take-off
    noise = float(np.mean([rest.acc_x_mps2.std(), rest.acc_y_mps2.std()]))
    gyro_bias = float(np.sqrt(np.mean(rest[["gyro_x_radps", "gyro_y_radps"]].mean().to_numpy() ** 2)))
    t = np.arange(max(imu.t_s.min(), gt.t_s.min()) + 1, min(imu.t_s.max(), gt.t_s.max()) - 1, 0.01)
    pos = np.column_stack([np.interp(t, gt.t_s, gt[c]) for c in ["x_m", "y_m", "z_m"]])
    q = np.column_stack([np.interp(t, gt.t_s, gt[c]) for c in ["qx", "qy", "qz", "qw"]])
    q /= np.linalg.norm(q, axis=1)[:, None]
    f = np.column_stack([np.interp(t, imu.t_s, signal.savgol_filter(imu[c].to_numpy(), 21, 2))
                         for c in ["acc_x_mps2", "acc_y_mps2", "acc_z_mps2"]])
    aw = Rotation.from_quat(q).apply(f) - np.array([0, 0, G])
    b, a = signal.butter(2, 2.0 / 50)  # 2 Hz: what the position filter integrates
    pdd = np.gradient(np.gradient(signal.filtfilt(b, a, pos, axis=0), 0.01, axis=0), 0.01, axis=0)
    e = (signal.filtfilt(b, a, aw, axis=0) - pdd)[pos[:, 2] > 0.3, :2]
    mean = e.mean(axis=0)
    ec = e - mean
    sd = float(np.sqrt(np.mean(ec ** 2)))
    taus = []
    for k in range(2):
        ac = np.correlate(ec[:, k], ec[:, k], "full")[len(ec) - 1:]
        ac /= ac[0]
        taus.append(float(np.argmax(ac < np.exp(-1)) * 0.01))
    adev = {}
    for tau in (1.0, 2.0, 4.0, 8.0):
        m = int(tau / 0.01)
        nb = len(ec) // m
        adev[tau] = float(np.mean([np.sqrt(0.5 * np.mean(np.diff(ec[: nb * m, k].reshape(nb, m).mean(1)) ** 2))
                                   for k in range(2)]))
    # A random walk of density K has Allan deviation K sqrt(tau / 3): the largest tau bounds K.
    walk_bound = adev[8.0] / np.sqrt(8.0 / 3.0)
    return {"noise_mps2": noise, "bias_mps2": float(np.sqrt(np.mean(mean ** 2))), "slow_sd_mps2": sd,
            "slow_tau_s": float(np.mean(taus)), "adev": adev, "walk_bound": float(walk_bound), "gyro_bias_radps": gyro_bias}


def flow_errors(d):
    fl = pd.read_csv(os.path.join(d, "flow.csv"))
    gt = pd.read_csv(os.path.join(d, "gt_pose.csv"))
    imu = pd.read_csv(os.path.join(d, "imu.csv"))
    tof = pd.read_csv(os.path.join(d, "tof.csv"))
    tt = fl.t_s.to_numpy()
    dt = np.diff(tt, prepend=np.nan)
    tg = gt.t_s.to_numpy()
    b, a = signal.butter(2, 5.0 / 50)
    sm = signal.filtfilt(b, a, gt[["x_m", "y_m", "z_m"]].to_numpy(), axis=0)
    p1 = np.column_stack([np.interp(tt, tg, sm[:, k]) for k in range(3)])
    p0 = np.column_stack([np.interp(tt - dt, tg, sm[:, k]) for k in range(3)])
    q = np.column_stack([np.interp(tt, tg, gt[c]) for c in ["qx", "qy", "qz", "qw"]])
    q /= np.linalg.norm(q, axis=1)[:, None]
    db = Rotation.from_quat(q).inv().apply(p1 - p0)
    z = p1[:, 2]
    gyr = np.column_stack([np.interp(tt, imu.t_s, imu[c]) for c in ["gyro_x_radps", "gyro_y_radps"]])
    ok = (z > 0.3) & (dt > 0.005) & (dt < 0.03)
    # flowdeck_v1v2.c: body-x motion is -dpixel_y, body-y motion -dpixel_x
    mx, my = -fl.dpixel_y.to_numpy(), -fl.dpixel_x.to_numpy()
    out = {}
    for name, m, dd, om in (("x", mx, db[:, 0], gyr[:, 1]), ("y", my, db[:, 1], gyr[:, 0])):
        X = np.column_stack([dd[ok] / z[ok], om[ok] * dt[ok]])
        c, *_ = np.linalg.lstsq(X, m[ok], rcond=None)
        out[name] = {"counts_per_rad": float(c[0]), "gyro_counts_per_rad": float(abs(c[1])),
                     "res_counts": float(np.std(m[ok] - X @ c))}
    scale = np.mean([out[k]["counts_per_rad"] for k in "xy"]) / MODEL_COUNTS_PER_RAD - 1
    scale_sd = abs(out["x"]["counts_per_rad"] - out["y"]["counts_per_rad"]) / 2 / MODEL_COUNTS_PER_RAD
    # The counts a rotation leaves after upstream's compensation (1.25 x the model's counts per radian),
    # as a fraction of the model's counts per radian: what the filter reads as displacement.
    gyro_left = np.mean([UPSTREAM_OMEGA_FACTOR * MODEL_COUNTS_PER_RAD - out[k]["gyro_counts_per_rad"] for k in "xy"]) \
        / MODEL_COUNTS_PER_RAD
    # The filter's own model (the model's counts per radian, exact compensation) against the data: its
    # residual, and the typical counts of a frame in flight.
    fw = [mx[ok] - MODEL_COUNTS_PER_RAD * (db[ok, 0] / z[ok] - UPSTREAM_OMEGA_FACTOR * gyr[ok, 1] * dt[ok]),
          my[ok] - MODEL_COUNTS_PER_RAD * (db[ok, 1] / z[ok] + UPSTREAM_OMEGA_FACTOR * gyr[ok, 0] * dt[ok])]
    fw_rms = float(np.sqrt(np.mean(np.concatenate(fw) ** 2)))
    typical_counts = float(MODEL_COUNTS_PER_RAD * np.median(np.hypot(db[ok, 0], db[ok, 1]) / z[ok]))
    zt = np.interp(tof.t_s, tg, gt.z_m)
    air = zt > 0.3
    e = tof.tof_m[air] - zt[air]
    return {"axes": out, "fw_rms_counts": fw_rms, "typical_counts": typical_counts, "scale_mean": float(scale), "scale_sd": float(scale_sd), "gyro_left": float(gyro_left),
            "tof_bias_m": float(np.median(e)), "tof_mad_m": mad(e), "n": int(ok.sum())}


def miluv_delays(d):
    mr = pd.read_csv(os.path.join(d, "ranges.csv"))
    mr["raw_err"] = mr.range_raw_m - mr.gt_range_m
    g = mr[mr.kind == "inter-robot"]
    ids = sorted(set(g.from_id) | set(g.to_id))
    ix = {k: i for i, k in enumerate(ids)}
    res = {}
    for col in ("raw_err", "err_m"):
        pm_ = g.groupby(["from_id", "to_id"])[col].median().reset_index()
        A = np.zeros((len(pm_), len(ids)))
        for k, (a, b, _) in enumerate(pm_.itertuples(index=False)):
            A[k, ix[a]] += 1
            A[k, ix[b]] += 1
        share, *_ = np.linalg.lstsq(A, pm_[col].to_numpy(), rcond=None)
        res[col] = (float(np.mean(share)), float(np.std(share, ddof=1)))
    return {"raw_pair_mean_m": 2 * res["raw_err"][0], "raw_share_sd_m": res["raw_err"][1],
            "calibrated_share_sd_m": res["err_m"][1], "calibrated_mad_m": mad(g.err_m),
            "calibrated_median_m": float(g.err_m.median()), "calibrated_sd_m": float(g.err_m.std()),
            "law": twr_tail_law(g.err_m)}


def twr_tail_law(err_m):
    """The LOS TWR error law (src/radio/twr_noise.h) by maximum likelihood: a Gaussian core N(mu, s^2) and,
    with probability w, a late first path mu + Exp(mean b) + N(0, s^2) (an exponentially modified Gaussian).
    Returns the parameters, the law's mean and sd, and the KS statistic against the sample."""
    e = np.sort(np.asarray(err_m, dtype=float))

    def unpack_(p):
        return p[0], np.exp(p[1]), 1.0 / (1.0 + np.exp(-p[2])), np.exp(p[3])

    def pdf(x, mu, s, w, b):
        return (1 - w) * stats.norm.pdf(x, mu, s) + w * stats.exponnorm.pdf(x, b / s, loc=mu, scale=s)

    def nll(p):
        return -np.sum(np.log(pdf(e, *unpack_(p)) + 1e-300))

    med = float(np.median(e))
    start = [med, np.log(mad(e)), -2.0, np.log(0.3)]
    r = optimize.minimize(nll, start, method="Nelder-Mead", options={"maxiter": 8000, "xatol": 1e-8, "fatol": 1e-9})
    mu, s, w, b = unpack_(r.x)

    def cdf(x):
        return (1 - w) * stats.norm.cdf(x, mu, s) + w * stats.exponnorm.cdf(x, b / s, loc=mu, scale=s)

    return {"core_mean_m": float(mu), "sigma_m": float(s), "tail_fraction": float(w), "tail_mean_m": float(b),
            "mean_m": float(mu + w * b), "sd_m": float(np.sqrt(s * s + w * (2 - w) * b * b)),
            "ks": float(stats.kstest(e, cdf).statistic), "ks_gauss": float(stats.kstest(e, "norm", (0.0, 0.16)).statistic),
            "n": int(len(e))}


# --- outputs -----------------------------------------------------------------------------------

def gross_clusters(root, df):
    """Per group: the gross rows (> 1 m from the group's median), their rate, and their densest 0.4 m
    window as a cluster (fraction, mean, sd); the rest are uniform over the offsets seen (as fit_channel.py)."""
    import fit_channel as fc
    by = {}
    for key, x, _ in fc.load_sessions(root):
        by.setdefault(key, []).append(x[np.abs(x) <= fc.CORRUPT_M])
    out = {}
    for key, xs in by.items():
        x = np.concatenate(xs)
        med = float(np.median(x))
        g = x[np.abs(x - med) > fc.GROSS_M]
        o = {"rate": len(g) / len(x), "n": int(len(g)), "cluster_frac": 0.0, "cluster_mean_m": 0.0, "cluster_sd_m": 0.0,
             "lo_m": 0.0, "hi_m": 0.0, "pos_frac": 0.0}
        if len(g):
            d = g - med
            srt = np.sort(d)
            j = np.searchsorted(srt, srt + 0.4, side="right")
            k = int(np.argmax(j - np.arange(len(srt))))
            inside = srt[k:j[k]]
            rest = np.setdiff1d(np.arange(len(srt)), np.arange(k, j[k]))
            o.update(cluster_frac=len(inside) / len(srt), cluster_mean_m=float(inside.mean()),
                     cluster_sd_m=float(inside.std()) if len(inside) > 1 else 0.0)
            rr = srt[rest] if len(rest) else srt
            o.update(lo_m=float(np.min(np.abs(rr))), hi_m=float(np.max(np.abs(rr))), pos_frac=float(np.mean(rr > 0)))
        out[key] = o
    return out


def write_placement_laws(path, df, gross):
    L = ['<?xml version="1.0" encoding="UTF-8"?>',
         "<!-- Generated by scripts/channel/fit_persistent.py (make channel-fit) from the UTIL static dataset",
         "     (Zhao, Goudar, Qiao, Schoellig, IJRR 2024); do not edit by hand. docs/errors.md.",
         "     Per group (fit_channel.py's groups and sign convention) the placement law of the error x:",
         "       bias_mean_m, bias_sd_m: mean and spread of the placements' medians (one bias per link and placement);",
         "       noise_mad_m: the within-placement MAD-sigma (mean over the placements), drawn per measurement as normal;",
         "       gross_rate: rows > 1 m from the group's median; of those, cluster_frac are",
         "         N(median + cluster_mean_m, cluster_sd_m^2) (the densest 0.4 m), the rest median + s U(lo, hi),",
         "         s = +1 with probability gross_pos_frac. -->",
         '<placements source="UTIL static dataset, utiasDSL/util-uwb-dataset 1342e5d">']
    for key in pm.group_order(df.group.unique()):
        gd = df[df.group == key]
        g = gross[key]
        sd = float(gd.median_m.std(ddof=1)) if len(gd) > 1 else 0.0
        L.append(f'  <placement group="{key.replace("-", "_")}" placements="{len(gd)}" bias_mean_m="{gd.median_m.mean():.5f}" '
                 f'bias_sd_m="{sd:.5f}" noise_mad_m="{gd.mad_m.mean():.5f}" gross_rate="{g["rate"]:.4g}" '
                 f'cluster_frac="{g["cluster_frac"]:.4g}" cluster_mean_m="{g["cluster_mean_m"]:.5f}" '
                 f'cluster_sd_m="{g["cluster_sd_m"]:.5f}" gross_lo_m="{g["lo_m"]:.5f}" gross_hi_m="{g["hi_m"]:.5f}" '
                 f'gross_pos_frac="{g["pos_frac"]:.4g}"/>')
    L.append("</placements>")
    # Written beside and renamed: a failed run never leaves a half-written preset.
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(L) + "\n")
    os.replace(tmp, path)


def r5(v):
    return f"{v:.5g}"


def consider_corr_m(gauss_corr_m):
    """The consider state's exponential length in distance travelled with the integral of the fitted Gaussian
    correlation exp(-(h/L)^2): the integral over h >= 0 is sqrt(pi) L / 2."""
    return float(np.sqrt(np.pi) * gauss_corr_m / 2.0)


def write_preset(path, vals, name="measured"):
    L = ['<?xml version="1.0"?>',
         f"<!-- The preset errors={name} (issue 20, docs/errors.md). Generated by scripts/channel/fit_persistent.py",
         "     (make channel-fit) from ../shared/data: the UTIL static dataset and two UTIL flights (W. Zhao, A. Goudar,",
         "     X. Qiao, A. P. Schoellig, IJRR 2024) and the MILUV peer-ranging file (Shalaby et al., IJRR 2025);",
         f"     do not edit by hand. Applied where errors={name} is set (command-line order; a preferences",
         "     file's later values win). The filter's settings at the end are chosen once, for every scenario",
         "     and scheme (docs/errors.md, \"What the filter is told\"). -->",
         "<parameters>"]
    for key, value, why in vals:
        L.append(f"  <!-- {why} -->")
        L.append(f"  <{key}>{value}</{key}>")
    L.append("</parameters>")
    # Written beside and renamed: a failed run never leaves a half-written preset.
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(L) + "\n")
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--static", default=os.path.join(DATA, "util-static-dataset.tar.xz"))
    ap.add_argument("--flights", default=os.path.join(DATA, "util-flights.tar.xz"))
    ap.add_argument("--out-dir", default=REPO)
    ap.add_argument("--calibration-only", action="store_true",
                    help="write only conf/errors/calibration/ (the flights' constellation calibrations)")
    a = ap.parse_args()
    if a.calibration_only:
        if not os.path.isfile(a.flights):
            print(f"fit_persistent: {a.flights}: no such file (expected the shared data tarball)", file=sys.stderr)
            return 2
        with tempfile.TemporaryDirectory(prefix="uwbsim-calib-") as tmp:
            unpack(a.flights, tmp)
            for fl in CALIBRATION_FLIGHTS:
                c = write_calibration(a.out_dir, os.path.join(tmp, "util-flights"), fl)
                print(f"{fl}: {c['pairs']} pairs, {c['rank']} free offsets, offsets sd {c['offset_sd']:.4f} m, residual sd "
                      f"{c['residual_sd']:.4f} m" + ("" if c["ring_closure_m"] is None else f", ring closure {c['ring_closure_m']:+.4f} m"))
        return 0
    for f in (a.static, a.flights):
        if not os.path.isfile(f):
            print(f"fit_persistent: {f}: no such file (expected the shared data tarball)", file=sys.stderr)
            return 2
    with tempfile.TemporaryDirectory(prefix="uwbsim-persist-") as tmp:
        unpack(a.static, tmp)
        unpack(a.flights, tmp)
        df = pm.placements(os.path.join(tmp, "static-dataset"))
        gross = gross_clusters(os.path.join(tmp, "static-dataset"), df)
        fd = os.path.join(tmp, "util-flights")
        t3, t3_drop = flight_residuals(os.path.join(fd, "0426-traj15"))
        an3 = pd.read_csv(os.path.join(fd, "0426-traj15", "anchors.csv")).set_index("id")
        t2, t2_drop = flight_residuals(os.path.join(fd, "const3-tdoa2-obs-log1"))
        t2_los = t2[~t2.idA.isin([5, 6])]  # pairs 5-6 and 6-7 cross the obstacles (util-flights.md)
        off3, off3_sd, off3_res, off3_pairs = anchor_offsets(t3)
        off2, off2_sd, off2_res, off2_pairs = anchor_offsets(t2_los)
        v3, v2 = variogram(t3), variogram(t2_los)
        imu2 = imu_errors(os.path.join(fd, "const3-tdoa2-obs-log1"))
        imu3 = imu_errors(os.path.join(fd, "0426-traj15"))
        flow = flow_errors(os.path.join(fd, "const3-tdoa2-obs-log1"))
        twr = miluv_delays(os.path.join(fd, "miluv-rangedev-20240203"))
        for fl in CALIBRATION_FLIGHTS:  # the twins' constellation calibrations (a separate output)
            write_calibration(a.out_dir, fd, fl)

    # LOS geometry: the feature set with the smallest leave-one-placement-out error.
    los_choice = {}
    for name, feats in pm.LOS_FEATURES.items():
        r = pd.DataFrame(pm.lopo(df, "los", feats))
        los_choice[name] = float(np.sqrt(np.mean((r.median_m - r.bias_q50_m) ** 2)))
    best = min(los_choice, key=lambda k: (round(los_choice[k], 6), k))
    lopo_rows = []
    for g in pm.group_order(df.group.unique()):
        lopo_rows += pm.lopo(df, g, pm.LOS_FEATURES[best] if g == "los" else [])
    lopo = pd.DataFrame(lopo_rows)
    los_model = pm.GroupModel(df[df.group == "los"], pm.LOS_FEATURES[best])
    los_sep = df[df.group == "los"].sep

    out_conf = os.path.join(a.out_dir, "conf", "errors")
    out_docs = os.path.join(a.out_dir, "docs", "channel")
    os.makedirs(out_conf, exist_ok=True)
    os.makedirs(out_docs, exist_ok=True)
    df.round(5).to_csv(os.path.join(out_docs, "placements.csv"), index=False, lineterminator="\n")
    lopo.round(5).to_csv(os.path.join(out_docs, "lopo.csv"), index=False, lineterminator="\n")

    c = dict(zip(["c0"] + pm.LOS_FEATURES[best], los_model.coef))
    # The static term in flight: the TDoA3 flight's 56 ordered pairs separate it from the anchor offsets (the TDoA2
    # ring cannot). Kept in the presets unless that flight rejects it (beta = 1 outside its 95 % interval).
    sep_lo, sep_hi = float(los_sep.min()), float(los_sep.max())
    transfer = sep_transfer(t3, an3, c.get("c0", 0.0), c.get("sep", 0.0), sep_lo, sep_hi)
    sep_kept = transfer is None or abs(transfer[0] - 1.0) <= transfer[1]
    sep_why = ("static LOS: placement median = c0 + c1 sep ({}, chosen by LOPO)".format(best) if sep_kept else
               "static LOS gives c0 = {:+.4f}, c1 = {:+.5f}; 0 here: the TDoA3 flight rejects it (beta = {:+.2f} +- {:.2f} "
               "over {} pairs, 1 if it held)".format(c.get("c0", 0.0), c.get("sep", 0.0), *transfer))
    link_sigma = v3["pair_bias_m"] / np.sqrt(2.0)  # a pair's field is the difference of two links' fields
    att_deg = np.degrees(imu2["slow_sd_mps2"] / G)
    law = twr["law"]
    vals = [
        ("channel_placement_file", "../channel/util_placement.xml",
         "with channel=fitted: each blocked link's error is a bias per (link, obstacle) plus noise (static data)"),
        ("sigma_tdoa_m", r5(v3["nugget_m"]), "TDoA3 flight: the variogram's nugget (per-pair noise at zero displacement)"),
        ("err_tdoa_anchor_offset_sigma_m", r5(off3_sd),
         f"TDoA3 flight: spread of the per-anchor offsets fitted to {off3_pairs} pair medians (TDoA2 flight: {off2_sd:.3f})"),
        ("err_link_bias_sigma_m", r5(link_sigma),
         f"TDoA3 flight: the variogram's sill {v3['pair_bias_m']:.3f} m per pair / sqrt 2 (TDoA2 LOS pairs: {v2['pair_bias_m']:.3f})"),
        ("err_link_bias_corr_m", r5(v3["corr_m"]), f"TDoA3 flight: the variogram's length (TDoA2: {v2['corr_m']:.3f} m)"),
        ("err_tdoa_sep_bias_m", r5(c.get("c0", 0.0)) if sep_kept else "0", sep_why),
        ("err_tdoa_sep_bias_per_m", r5(c.get("sep", 0.0)) if sep_kept else "0", "static LOS: c1" if sep_kept else
         "see err_tdoa_sep_bias_m"),
        ("err_tdoa_sep_min_m", r5(sep_lo), "static LOS: the separations the fit saw"),
        ("err_tdoa_sep_max_m", r5(sep_hi), "static LOS: the separations the fit saw"),
        ("err_anchor_survey_sigma_m", "0.01",
         "not in the data: a tape/laser survey of the anchors, 1 cm per axis (assumption, docs/errors.md)"),
        ("err_twr_calibrated", "true", "the antenna delays calibrated, as in the MILUV ranges (range_m)"),
        ("err_twr_delay_mean_m", r5(twr["raw_pair_mean_m"]), "MILUV inter-robot: raw (uncalibrated) range bias of a pair"),
        ("err_twr_delay_sigma_m", r5(twr["raw_share_sd_m"]), "MILUV inter-robot: spread of the radios' raw shares"),
        ("err_twr_delay_residual_m", r5(twr["calibrated_share_sd_m"]), "MILUV inter-robot: spread of the calibrated shares"),
        ("sigma_twr_m", r5(law["sigma_m"]), f"MILUV inter-robot ({law['n']} calibrated ranges): the error law's Gaussian core "
         f"(maximum likelihood; KS {law['ks']:.3f}, the thesis's N(0, 0.16^2) {law['ks_gauss']:.3f})"),
        ("err_twr_core_mean_m", r5(law["core_mean_m"]), "MILUV inter-robot: the core's mean"),
        ("err_twr_tail_fraction", r5(law["tail_fraction"]), "MILUV inter-robot: share of ranges with a late first path"),
        ("err_twr_tail_mean_m", r5(law["tail_mean_m"]),
         f"MILUV inter-robot: its mean excess (the law's mean {law['mean_m']:+.3f} m, sd {law['sd_m']:.3f} m)"),
        ("accel_noise_sigma_mps2", r5(imu2["noise_mps2"]), "TDoA2 flight (Flowdeck vehicle) IMU at rest: per-sample noise"),
        ("accel_bias_sigma_mps2", r5(imu2["bias_mps2"]), "TDoA2 flight: mean horizontal acceleration error airborne (rms of the axes)"),
        ("accel_bias_walk_mps2_sqrt_s", r5(imu2["walk_bound"]),
         "TDoA2 flight: bound from the Allan deviation at 8 s (no walk is visible below it)"),
        ("err_attitude_sigma_deg", r5(att_deg), "TDoA2 flight: slow (2 Hz) horizontal acceleration error as a tilt, g tan(e)"),
        ("err_attitude_tau_s", r5(imu2["slow_tau_s"]), "TDoA2 flight: its 1/e correlation time"),
        ("err_flow_scale_mean", r5(flow["scale_mean"]), "TDoA2 flight: Flowdeck counts per radian against the model's 488"),
        ("err_flow_scale_sigma", r5(flow["scale_sd"]), "TDoA2 flight: half the difference of the two axes' scales"),
        ("err_flow_gyro_scale", r5(flow["gyro_left"]), "TDoA2 flight: rotation left after upstream's 1.25 x compensation"),
        ("err_flow_gyro_bias_radps", r5(imu2["gyro_bias_radps"]), "TDoA2 flight: gyro mean at rest"),
        ("err_tof_bias_m", r5(flow["tof_bias_m"]), "TDoA2 flight: ToF against Vicon, airborne"),
        # What the filter is told: the same fitted values, once. The persistent TDOA terms as Schmidt consider
        # states (docs/errors.md, "Remedy 2"): R is the nugget alone, the link fields and anchor offsets are told
        # with their spread and persistence (an exponential with the fitted Gaussian correlation's integral length).
        ("ekf_sigma_tdoa_m", r5(v3["nugget_m"]), "told: the nugget (the persistent terms are the consider states below)"),
        ("ekf_link_bias_sigma_m", r5(link_sigma), "told: the link field's spread (err_link_bias_sigma_m)"),
        ("ekf_link_bias_corr_m", r5(consider_corr_m(v3["corr_m"])),
         f"told: the field's length as an exponential, sqrt(pi) L / 2 for the fitted L = {v3['corr_m']:.3f} m"),
        ("ekf_anchor_offset_sigma_m", r5(off3_sd), "told: the anchor offsets' spread (err_tdoa_anchor_offset_sigma_m)"),
        ("ekf_tdoa_recover_sigma", FILTER["tdoa_recover_sigma"],
         "told: a TDOA beyond 5 sigma of its predicted spread is rejected, and after a run of them P is widened"),
        ("ekf_tdoa_recover_after", FILTER["tdoa_recover_after"], "told: the run's length (0.1 s of TDOA at 50 Hz)"),
        ("ekf_accel_noise_sigma_mps2", r5(imu2["noise_mps2"]), "told: the accelerometer noise"),
        ("ekf_accel_bias_sigma_mps2", r5(imu2["bias_mps2"]), "told: the bias spread"),
        ("ekf_bias_walk_mps2_sqrt_s", r5(imu2["walk_bound"]), "told: the fitted bias walk (the Allan bound)"),
        # The attitude error is an Ornstein-Uhlenbeck acceleration (sigma, tau ~ 0.5 s), far shorter than the filter's
        # time scales: told as the white acceleration of the same spectral density 2 sigma^2 tau, per EKF step.
        ("ekf_accel_model_mps2", r5(imu2["slow_sd_mps2"] * np.sqrt(2 * imu2["slow_tau_s"] * EKF_HZ)),
         f"told: the attitude error as white acceleration, sigma sqrt(2 tau ekf_hz) at ekf_hz = {EKF_HZ}"),
        ("ekf_flow_sigma_counts", r5(np.sqrt(flow["fw_rms_counts"] ** 2 + FLOW_SHARED_FRAMES *
                                             (flow["scale_mean"] * flow["typical_counts"]) ** 2)),
         f"told: the firmware model's residual {flow['fw_rms_counts']:.2f} counts, and the scale error on the flight's "
         f"typical {flow['typical_counts']:.2f} counts shared by {FLOW_SHARED_FRAMES} frames (1 s)"),
        ("ekf_sigma_twr_m", r5(law["sd_m"]), "told: the TWR error law's standard deviation (MILUV inter-robot)"),
        ("robust", FILTER["robust"], "told: no robust kernel (1.6 % of the in-flight TDOA beyond 1 m; cauchy raised the NEES)"),
        ("ekf_tdoa_iterations", FILTER["tdoa_iterations"],
         "told: the iterated TDOA update (a long blind stretch otherwise ends in a jump out of the room)"),
    ]
    write_preset(os.path.join(out_conf, "measured.xml"), vals)
    # errors=measured_tdoa2: the same preset with the TDOA terms of the TDoA2 flight (its LOS pairs), for
    # a TDoA2 system (the const3 flight's twin, docs/real_flights.md); the told spread from the same rule.
    tdoa2 = {
        "sigma_tdoa_m": (r5(v2["nugget_m"]), "TDoA2 flight, LOS pairs: the variogram's nugget"),
        "err_tdoa_anchor_offset_sigma_m": (r5(off2_sd), f"TDoA2 flight: spread of the per-anchor offsets fitted to "
                                           f"{off2_pairs} pair medians"),
        "err_link_bias_sigma_m": (r5(v2["pair_bias_m"] / np.sqrt(2.0)),
                                  f"TDoA2 flight, LOS pairs: the variogram's sill {v2['pair_bias_m']:.3f} m per pair / sqrt 2"),
        "err_link_bias_corr_m": (r5(v2["corr_m"]), "TDoA2 flight, LOS pairs: the variogram's length"),
        "ekf_sigma_tdoa_m": (r5(v2["nugget_m"]), "told: the nugget, TDoA2 (the persistent terms are the consider states)"),
        "ekf_link_bias_sigma_m": (r5(v2["pair_bias_m"] / np.sqrt(2.0)), "told: the link field's spread, TDoA2"),
        "ekf_link_bias_corr_m": (r5(consider_corr_m(v2["corr_m"])),
                                 f"told: the field's length as an exponential, sqrt(pi) L / 2 for the TDoA2 L = {v2['corr_m']:.3f} m"),
        "ekf_anchor_offset_sigma_m": (r5(off2_sd), "told: the anchor offsets' spread, TDoA2"),
    }
    vals2 = [(k, *tdoa2[k]) if k in tdoa2 else (k, v, w) for k, v, w in vals]
    write_preset(os.path.join(out_conf, "measured_tdoa2.xml"), vals2, "measured_tdoa2")
    os.makedirs(os.path.join(a.out_dir, "conf", "channel"), exist_ok=True)
    write_placement_laws(os.path.join(a.out_dir, "conf", "channel", "util_placement.xml"), df, gross)

    # --- report ---
    L = ["# Errors that persist: the fit (issue 20)", "",
         "Generated by `scripts/channel/fit_persistent.py` (`make channel-fit`); the model is in `docs/errors.md`.",
         "Data: UTIL static dataset and two UTIL flights (W. Zhao, A. Goudar, X. Qiao, A. P. Schoellig, *UTIL: An",
         "Ultra-wideband Time-difference-of-arrival Indoor Localization Dataset*, IJRR 2024); MILUV",
         "(Shalaby et al., *MILUV: A Multi-UAV Indoor Localization dataset with UWB and Vision*, IJRR 2025).", "",
         "## Leave-one-placement-out (the acceptance)", "",
         "Each placement predicted by its group's model fitted without it: the median inside the predicted",
         "2.5-97.5 % interval of the placement bias, the MAD-sigma within +-30 % of the predicted noise.",
         "In sample: the same model fitted on all placements of the group.", "",
         "| group | placements | median inside | MAD within 30 % | both | in-sample: median inside | MAD within 30 % |",
         "|---|---|---|---|---|---|---|"]
    for g in pm.group_order(df.group.unique()):
        gd = df[df.group == g]
        feats = pm.LOS_FEATURES[best] if g == "los" else []
        r = lopo[lopo.group == g] if len(lopo) else lopo
        if len(gd) < len(feats) + 3:
            L.append(f"| {g} | {len(gd)} | — | — | — | — | — |")
            continue
        m = pm.GroupModel(gd, feats)
        ins = [m.predict(row) for _, row in gd.iterrows()]
        in_med = np.mean([p["bias_q025_m"] <= mm <= p["bias_q975_m"] for p, mm in zip(ins, gd.median_m)])
        in_mad = np.mean([abs(md - p["noise_mad_m"]) <= 0.3 * p["noise_mad_m"] for p, md in zip(ins, gd.mad_m)])
        L.append(f"| {g} | {len(r)} | {r.median_inside.mean():.0%} | {r.mad_within_30pct.mean():.0%} | "
                 f"{r.both.mean():.0%} | {in_med:.0%} | {in_mad:.0%} |")
    L += ["", f"All placements with a LOPO prediction: {len(lopo)}; median inside {lopo.median_inside.mean():.1%}, "
          f"MAD within 30 % {lopo.mad_within_30pct.mean():.1%}, both {lopo.both.mean():.1%}. "
          "A group of one placement (metal multipath) cannot be left out.", "",
          "LOS feature sets (LOPO RMSE of the predicted median, m): " +
          ", ".join(f"{k} {v:.4f}" for k, v in los_choice.items()) + f"; chosen: **{best}**, "
          "coefficients " + ", ".join(f"{k} = {v:+.5f}" for k, v in c.items()) +
          f" (sep in m; residual s = {los_model.s:.4f} m).", "",
          "In flight (`sep_transfer`): the TDoA3 flight's pair medians regressed on the anchor offsets and beta times "
          "this term as the simulator applies it: " +
          ("not separable." if transfer is None else f"beta = {transfer[0]:+.2f} +- {transfer[1]:.2f} (95 %, {transfer[2]} pairs; "
           "1 if the static term held, 0 if the flight shows none).") +
          (" The presets keep it." if sep_kept else " The presets carry it at 0."), "",
          "Placements that miss (LOPO):", "",
          "| placement | median | MAD | predicted interval | predicted noise |", "|---|---|---|---|---|"]
    for _, r in lopo[~lopo.both].iterrows():
        L.append(f"| {r.placement} | {r.median_m:+.3f} | {r.mad_m:.3f} | [{r.bias_q025_m:+.3f}, {r.bias_q975_m:+.3f}] | "
                 f"{r.noise_mad_m:.3f} |")
    L += ["", "## Flights: the TDOA residual against Vicon", "",
          f"Airborne (z > 0.3 m), physically possible values only (dropped: TDoA3 {t3_drop}, TDoA2 {t2_drop} rows).", "",
          "| flight | rows | anchor offsets sd | pair residual after offsets | nugget | pair bias (sill) | correlation length |",
          "|---|---|---|---|---|---|---|",
          f"| 0426-traj15 (TDoA3) | {len(t3)} | {off3_sd:.3f} m | {off3_res:.3f} m | {v3['nugget_m']:.3f} m | "
          f"{v3['pair_bias_m']:.3f} m | {v3['corr_m']:.3f} m |",
          f"| const3 (TDoA2, LOS pairs) | {len(t2_los)} | {off2_sd:.3f} m | {off2_res:.3f} m | {v2['nugget_m']:.3f} m | "
          f"{v2['pair_bias_m']:.3f} m | {v2['corr_m']:.3f} m |", "",
          "Offsets (m, anchors 0..7): TDoA3 " + " ".join(f"{v:+.3f}" for v in off3) + "; TDoA2 " +
          " ".join(f"{v:+.3f}" for v in off2) + ". TDoA2 pairs only consecutive anchors (a ring), so its offsets are",
          "as many unknowns as pairs and fit exactly; TDoA3 has 56 ordered pairs for 8 offsets.", "",
          "Variogram (robust: MAD of the differences squared / 2) against the tag's displacement h:", "",
          "| h [m] | " + " | ".join(f"{h:.3f}" for h in v3["h"]) + " |", "|---|" + "---|" * len(v3["h"]),
          "| TDoA3 sqrt(gamma) [m] | " + " | ".join(f"{np.sqrt(g):.3f}" for g in v3["gamma"]) + " |",
          "| TDoA2 sqrt(gamma) [m] | " + " | ".join(f"{np.sqrt(g):.3f}" for g in v2["gamma"]) + " |", "",
          "## Flights: IMU, flow, ToF; MILUV: TWR", "",
          "| quantity | TDoA2 flight (Flowdeck) | TDoA3 flight |", "|---|---|---|",
          f"| accelerometer noise at rest, per sample [m/s²] | {imu2['noise_mps2']:.4f} | {imu3['noise_mps2']:.4f} |",
          f"| mean horizontal acceleration error airborne [m/s²] | {imu2['bias_mps2']:.3f} | {imu3['bias_mps2']:.3f} |",
          f"| its slow (2 Hz) spread [m/s²] / 1/e time [s] | {imu2['slow_sd_mps2']:.3f} / {imu2['slow_tau_s']:.2f} | "
          f"{imu3['slow_sd_mps2']:.3f} / {imu3['slow_tau_s']:.2f} |",
          "| Allan deviation at 1, 2, 4, 8 s [m/s²] | " + ", ".join(f"{v:.4f}" for v in imu2["adev"].values()) + " | " +
          ", ".join(f"{v:.4f}" for v in imu3["adev"].values()) + " |",
          f"| bias-walk bound [m/s²/√s] | {imu2['walk_bound']:.4f} | {imu3['walk_bound']:.4f} |", "",
          f"Flow (TDoA2 flight, {flow['n']} frames): counts per radian of translation x {flow['axes']['x']['counts_per_rad']:.1f}, "
          f"y {flow['axes']['y']['counts_per_rad']:.1f} (model {MODEL_COUNTS_PER_RAD:.1f}: scale error {flow['scale_mean']:+.3f}); "
          f"counts per radian of rotation x {flow['axes']['x']['gyro_counts_per_rad']:.1f}, y {flow['axes']['y']['gyro_counts_per_rad']:.1f} "
          f"(upstream subtracts {UPSTREAM_OMEGA_FACTOR * MODEL_COUNTS_PER_RAD:.1f}: {flow['gyro_left']:+.3f} of the rotation is left); "
          f"residual {flow['axes']['x']['res_counts']:.2f} / {flow['axes']['y']['res_counts']:.2f} counts. "
          f"ToF: bias {flow['tof_bias_m']:+.4f} m, MAD {flow['tof_mad_m']:.4f} m.", "",
          f"MILUV inter-robot TWR: raw (uncalibrated) pair bias {twr['raw_pair_mean_m']:+.3f} m, per-radio share spread "
          f"{twr['raw_share_sd_m']:.3f} m; calibrated: median {twr['calibrated_median_m']:+.3f} m, MAD {twr['calibrated_mad_m']:.3f} m, "
          f"sd {twr['calibrated_sd_m']:.3f} m, per-radio share spread {twr['calibrated_share_sd_m']:.3f} m.", ""]
    with open(os.path.join(out_docs, "persistent_report.md"), "w") as f:
        f.write("\n".join(L))
    print(f"LOPO: {len(lopo)} placements, both criteria {lopo.both.mean():.1%}; LOS features: {best}")
    for key, value, _ in vals:
        print(f"  {key} = {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
