#!/usr/bin/env python3
"""The placement model's prediction for one static recording's geometry (issue 20).

  predict.py --pose FILE_pose.txt [--placements CSV] [--exclude-own]

Prints JSON: group, noise_mad_m (the within-placement MAD-sigma of the error),
bias_q025_m, bias_q50_m, bias_q975_m (quantiles of the placement bias for that
geometry), in fit_channel.py's sign convention (the excess on the blocked link for
anchor-tag recordings, tdoa12 - (d2 - d1) otherwise). The model is fitted on
docs/channel/placements.csv (written by fit_persistent.py from the UTIL static dataset,
Zhao et al. IJRR 2024); --exclude-own leaves the recording of the same folder out of
the fit (the leave-one-placement-out prediction). The group comes from the pose file's
path or name (<material>-<anTag|anAn>-data<k>_pose.txt, los/...) and its geometry.
Exit 2 with a message on a bad pose file or an unknown group.
"""
import argparse
import json
import os
import sys

import numpy as np
import pandas as pd

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import persistent_model as pm  # noqa: E402
import fit_channel as fc  # noqa: E402

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pose", required=True, help="a static recording's *_pose.txt")
    ap.add_argument("--placements", default=os.path.join(REPO, "docs", "channel", "placements.csv"))
    ap.add_argument("--exclude-own", action="store_true", help="fit without the recording of this folder")
    a = ap.parse_args()
    try:
        pose = fc.read_pose(a.pose)
        for k in ("an1_p", "an2_p", "tag_p"):
            if k not in pose or len(pose[k]) != 3:
                raise ValueError(f"{a.pose}: no 3-D position '{k}'")
        group, _ = pm.group_of_pose(a.pose, pose)
    except (OSError, ValueError) as e:
        print(f"predict.py: {e}", file=sys.stderr)
        return 2
    df = pd.read_csv(a.placements)
    if a.exclude_own:
        own = os.path.basename(os.path.dirname(os.path.abspath(a.pose)))
        parent = os.path.basename(os.path.dirname(os.path.dirname(os.path.abspath(a.pose))))
        df = df[~df.placement.str.endswith(f"{parent}/{own}")]
    g = df[df.group == group]
    features = pm.features_of(group, choice=None) if group != "los" else pm.LOS_FEATURES[los_choice(df)]
    if len(g) < len(features) + 2:
        print(f"predict.py: group '{group}' has {len(g)} placements to fit, too few for an interval", file=sys.stderr)
        return 2
    pr = pm.GroupModel(g, features).predict(pm.geometry(pose))
    out = {"group": group, **{k: round(float(v), 5) for k, v in pr.items()}}
    out = {k: out[k] for k in ("group", "noise_mad_m", "bias_q025_m", "bias_q50_m", "bias_q975_m")}
    print(json.dumps(out))
    return 0


def los_choice(df):
    """The LOS feature set with the smallest leave-one-placement-out error (as fit_persistent.py chooses)."""
    best, best_err = None, None
    for name, feats in pm.LOS_FEATURES.items():
        r = pd.DataFrame(pm.lopo(df, "los", feats))
        err = round(float(np.sqrt(np.mean((r.median_m - r.bias_q50_m) ** 2))), 6)
        if best_err is None or (err, name) < (best_err, best):
            best, best_err = name, err
    return best


if __name__ == "__main__":
    sys.exit(main())
