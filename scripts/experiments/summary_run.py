"""One run of the simulator for the experiment scripts: `swarmulator ARGS --summary TMP --quiet`, its summary.

    from summary_run import summary_run
    s = summary_run(binary, ["--conf", conf, "--seed", "3", "--set", "scheme=cu"], cwd=ROOT, who="flown_tests.py")

A run that fails, or whose summary holds a non-finite value of `finite` (default rmse_m, nees), ends the
script with a message naming the command (a result is right or it is an error); with on_error=None the
caller gets None instead (errors_ablation.py counts such runs). The temporary summary is always removed.
"""
import json
import math
import os
import subprocess
import sys
import tempfile


class RunFailed(Exception):
    pass


def summary_run(binary, args, cwd=None, who="run", finite=("rmse_m", "nees"), on_error="exit", tmp_dir=None):
    fd, path = tempfile.mkstemp(suffix=".json", dir=tmp_dir)
    os.close(fd)
    cmd = [binary] + list(args) + ["--quiet", "--summary", path]
    try:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
        if p.returncode != 0:
            raise RunFailed(f"{who}: {' '.join(cmd)} failed (exit {p.returncode}): {p.stdout}{p.stderr}".rstrip())
        with open(path) as f:
            s = json.load(f)
        for key in finite:
            if not math.isfinite(s[key]):
                raise RunFailed(f"{who}: {' '.join(cmd)}: {key} is {s[key]}")
        return s
    except RunFailed as e:
        if on_error is None:
            return None
        sys.exit(str(e))
    finally:
        if os.path.exists(path):
            os.remove(path)


def sets_args(sets):
    """--set KEY=VALUE for each of sets."""
    out = []
    for s in sets:
        out += ["--set", s]
    return out
