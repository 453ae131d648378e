"""The placement model of the static UTIL data (issue 20, SPEC 3.7): shared by
fit_persistent.py (fit, leave-one-placement-out validation) and predict.py.

One row per recording ("placement"): its group (as fit_channel.py groups them), the
median and the within-placement MAD-sigma of its error sample x (fit_channel.py's
sign convention: the excess on the blocked link for anchor-tag recordings,
tdoa12 - (d2 - d1) otherwise; gross rows, > 1 m from the median, left out of the MAD)
and its geometry from the pose file.

The model of a group, fitted on a set of placements:
  * the placement bias (the median) is linear in geometry features (LOS: the
    difference of the two tag-anchor distances and the anchor separation, as chosen
    by leave-one-placement-out; other groups: a constant, their geometry is the same
    in every recording), with a Student-t prediction interval
    yhat +- t_{0.975, n-p} s sqrt(1 + h) (h the leverage of the new geometry);
  * the within-placement noise (MAD-sigma) is the mean of the placements' MADs.
"""
import os

import numpy as np
import pandas as pd
from scipy import stats

import fit_channel as fc

# Candidate feature sets of the LOS placement bias: "dd" = d2 - d1 (the range bias per metre of
# link length, differenced), "sep" = |an1 - an2| (the anchors' own time of flight enters TDoA3).
LOS_FEATURES = {"const": [], "dd": ["dd"], "sep": ["sep"], "dd+sep": ["dd", "sep"]}


def geometry(pose):
    an1, an2, tag = pose["an1_p"], pose["an2_p"], pose["tag_p"]
    d1, d2 = float(np.linalg.norm(tag - an1)), float(np.linalg.norm(tag - an2))
    return {"d1": d1, "d2": d2, "dd": d2 - d1, "sep": float(np.linalg.norm(an1 - an2))}


def group_of_pose(path, pose):
    """The group of a recording from its pose file's path (material and link type are in the folder
    or file name, fit_channel.py's layout) and, for anchor-tag recordings, which link is blocked."""
    parts = os.path.normpath(os.path.abspath(path)).split(os.sep)
    name = os.path.basename(path)
    if "los" in parts and "nlos" not in parts or name.startswith("los-data"):
        return "los", 1.0
    link = "anTag" if "anTag" in parts or "-anTag-" in name else "anAn" if "anAn" in parts or "-anAn-" in name else None
    material = None
    for m in fc.MATERIALS:
        if m in parts or name.startswith(m + "-"):
            material = m
    if link is None or material is None:
        raise ValueError(f"{path}: cannot tell the group (expected the static dataset's layout, "
                         "<material>-<anTag|anAn>-data<k>_pose.txt or los/...)")
    if link == "anAn":
        return f"anchor_anchor/{material}", 1.0
    poly = fc.obstacle_polygon(pose)
    an1, an2, tag = pose["an1_p"], pose["an2_p"], pose["tag_p"]
    b1 = fc.segment_crosses_polygon(an1[:2], tag[:2], poly)
    b2 = fc.segment_crosses_polygon(an2[:2], tag[:2], poly)
    if b1 == b2:
        raise ValueError(f"{path}: the obstacle blocks {'both' if b1 else 'neither'} anchor-tag link(s)")
    mp = "data-mp" in name or "data-mp" in parts
    return f"anchor_tag/{material}" + ("-multipath" if mp else ""), (-1.0 if b1 else 1.0)


def placements(root):
    """One row per recording of the unpacked static dataset."""
    rows = []
    for key, x, name in fc.load_sessions(root):
        pose_files = [f for f in os.listdir(os.path.join(root, name)) if f.endswith("_pose.txt")]
        pose = fc.read_pose(os.path.join(root, name, pose_files[0]))
        x = x[np.abs(x) <= fc.CORRUPT_M]
        med = float(np.median(x))
        body = x[np.abs(x - med) <= fc.GROSS_M]
        mad = float(1.4826 * np.median(np.abs(body - np.median(body))))
        row = {"group": key, "placement": name, "rows": len(x), "median_m": med, "mad_m": mad,
               "gross": int(len(x) - len(body))}
        row.update(geometry(pose))
        rows.append(row)
    return pd.DataFrame(rows)


class GroupModel:
    def __init__(self, df, features):
        self.features = list(features)
        self.n = len(df)
        X = self.design(df)
        y = df["median_m"].to_numpy()
        self.p = X.shape[1]
        self.coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        dof = self.n - self.p
        res = y - X @ self.coef
        self.dof = dof
        self.s = float(np.sqrt(np.sum(res ** 2) / dof)) if dof > 0 else float("nan")
        self.xtx_inv = np.linalg.pinv(X.T @ X)
        self.noise = float(df["mad_m"].mean())

    def design(self, df):
        cols = [np.ones(len(df))] + [df[f].to_numpy(dtype=float) for f in self.features]
        return np.column_stack(cols)

    def predict(self, geom):
        x0 = np.array([1.0] + [geom[f] for f in self.features])
        q50 = float(x0 @ self.coef)
        if not (self.dof > 0) or not np.isfinite(self.s):
            return {"noise_mad_m": self.noise, "bias_q025_m": float("nan"), "bias_q50_m": q50, "bias_q975_m": float("nan")}
        h = float(x0 @ self.xtx_inv @ x0)
        half = float(stats.t.ppf(0.975, self.dof)) * self.s * np.sqrt(1.0 + h)
        return {"noise_mad_m": self.noise, "bias_q025_m": q50 - half, "bias_q50_m": q50, "bias_q975_m": q50 + half}


def features_of(group, choice=None):
    if group == "los":
        return LOS_FEATURES[choice or "dd+sep"]
    return []


def lopo(df, group, features):
    """Each placement of the group predicted by the model fitted without it."""
    g = df[df["group"] == group].reset_index(drop=True)
    out = []
    for i in range(len(g)):
        train = g.drop(index=i)
        if len(train) < len(features) + 2:
            continue
        m = GroupModel(train, features)
        pr = m.predict(g.loc[i])
        med, mad = g.loc[i, "median_m"], g.loc[i, "mad_m"]
        inside = pr["bias_q025_m"] <= med <= pr["bias_q975_m"]
        mad_ok = abs(mad - pr["noise_mad_m"]) <= 0.30 * pr["noise_mad_m"]
        out.append({"group": group, "placement": g.loc[i, "placement"], "median_m": med, "mad_m": mad, **pr,
                    "median_inside": bool(inside), "mad_within_30pct": bool(mad_ok), "both": bool(inside and mad_ok)})
    return out


def group_order(keys):
    return fc.group_order(set(keys))
