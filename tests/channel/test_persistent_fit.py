"""Issue 20: the committed leave-one-placement-out validation passes its acceptance, predict.py answers
for a static recording's geometry in fit_channel.py's sign convention, and bad input exits 2."""
import csv
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import unittest

REPO = os.environ.get("UWBSIM_REPO", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
PREDICT = os.path.join(REPO, "scripts", "channel", "predict.py")
LOPO = os.path.join(REPO, "docs", "channel", "lopo.csv")
DATA = os.path.join(REPO, "..", "shared", "data", "util-static-dataset.tar.xz")


def rows():
    with open(LOPO, newline="") as f:
        return list(csv.DictReader(f))


class Lopo(unittest.TestCase):
    def test_acceptance_overall_and_per_group(self):
        r = rows()
        self.assertGreaterEqual(len(r), 80)
        both = [x["both"] == "True" for x in r]
        self.assertGreaterEqual(sum(both) / len(both), 0.80)
        groups = {}
        for x in r:
            groups.setdefault(x["group"], []).append(x["both"] == "True")
        for g, v in groups.items():
            self.assertGreaterEqual(sum(v) / len(v), 0.80, g)

    def test_interval_is_ordered(self):
        for x in rows():
            self.assertLess(float(x["bias_q025_m"]), float(x["bias_q50_m"]))
            self.assertLess(float(x["bias_q50_m"]), float(x["bias_q975_m"]))


class Predict(unittest.TestCase):
    def run_predict(self, *args):
        return subprocess.run([sys.executable, PREDICT, *args], capture_output=True, text=True)

    def test_missing_pose_exits_2(self):
        p = self.run_predict("--pose", "/no/such/x_pose.txt")
        self.assertEqual(p.returncode, 2)
        self.assertIn("x_pose.txt", p.stderr)

    @unittest.skipUnless(os.path.isfile(DATA), "the UTIL static dataset is not beside the tree")
    def test_lopo_prediction_matches_the_table(self):
        with tempfile.TemporaryDirectory() as tmp:
            with tarfile.open(DATA) as t:
                t.extractall(tmp, filter="data") if hasattr(tarfile, "data_filter") else t.extractall(tmp)
            pose = os.path.join(tmp, "static-dataset", "nlos", "anTag", "metal", "data2", "metal-anTag-data2_pose.txt")
            p = self.run_predict("--pose", pose, "--exclude-own")
            self.assertEqual(p.returncode, 0, p.stderr)
            out = json.loads(p.stdout)
            self.assertEqual(list(out), ["group", "noise_mad_m", "bias_q025_m", "bias_q50_m", "bias_q975_m"])
            self.assertEqual(out["group"], "anchor_tag/metal")
            row = [x for x in rows() if x["placement"] == "nlos/anTag/metal/data2"][0]
            for k in ("noise_mad_m", "bias_q025_m", "bias_q50_m", "bias_q975_m"):
                self.assertAlmostEqual(out[k], float(row[k]), places=4)
            self.assertGreater(out["bias_q50_m"], 0.1)  # metal lengthens the blocked link: positive excess


FLIGHTS = os.path.join(REPO, "..", "shared", "data", "util-flights.tar.xz")


class Presets(unittest.TestCase):
    @unittest.skipUnless(os.path.isfile(DATA) and os.path.isfile(FLIGHTS), "the shared data is not beside the tree")
    def test_refit_writes_the_committed_presets(self):
        """conf/errors/*.xml say 'do not edit by hand': the fit must reproduce them byte for byte."""
        with tempfile.TemporaryDirectory() as tmp:
            p = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "channel", "fit_persistent.py"),
                                "--out-dir", tmp], capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, p.stderr)
            for name in ("measured.xml", "measured_tdoa2.xml"):
                with open(os.path.join(tmp, "conf", "errors", name), "rb") as a, \
                        open(os.path.join(REPO, "conf", "errors", name), "rb") as b:
                    self.assertEqual(a.read(), b.read(), f"conf/errors/{name} differs from what the fit writes")
            self.assert_calibrations(tmp)

    def assert_calibrations(self, tmp):
        for flight in ("const3-tdoa2-obs-log1", "0426-traj15"):
            for suffix in ("", "_pairs"):
                name = os.path.join("conf", "errors", "calibration", flight + suffix + ".csv")
                with open(os.path.join(tmp, name), "rb") as a, open(os.path.join(REPO, name), "rb") as b:
                    self.assertEqual(a.read(), b.read(), f"{name} differs from what the fit writes")

    @unittest.skipUnless(os.path.isfile(FLIGHTS), "the shared flights are not beside the tree")
    def test_calibration_only_writes_the_committed_calibrations(self):
        """--calibration-only: the twins' constellation calibrations alone, from the flights alone."""
        with tempfile.TemporaryDirectory() as tmp:
            p = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "channel", "fit_persistent.py"),
                                "--out-dir", tmp, "--calibration-only"], capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertEqual(sorted(os.listdir(os.path.join(tmp, "conf", "errors"))), ["calibration"])
            self.assert_calibrations(tmp)

    def test_committed_calibrations_are_what_the_twin_reads(self):
        """Header, every anchor once with offsets summing to 0; _pairs adds each ordered pair the flight has."""
        for flight, n_pairs in (("const3-tdoa2-obs-log1", 8), ("0426-traj15", 56)):
            for suffix in ("", "_pairs"):
                with open(os.path.join(REPO, "conf", "errors", "calibration", flight + suffix + ".csv")) as f:
                    rows = [r for r in f.read().splitlines() if r and not r.startswith("#")]
                self.assertEqual(rows[0], "kind,a,b,offset_m")
                anchors = [r.split(",") for r in rows[1:] if r.startswith("anchor,")]
                pairs = [r for r in rows[1:] if r.startswith("pair,")]
                self.assertEqual([int(a[1]) for a in anchors], list(range(8)))
                self.assertAlmostEqual(sum(float(a[3]) for a in anchors), 0.0, delta=1e-4)
                self.assertEqual(len(pairs), n_pairs if suffix else 0)


class SepTransfer(unittest.TestCase):
    """sep_transfer (fit_persistent.py) separates the static separation term from the anchor offsets on a
    flight with every ordered pair: it gives beta = 1 where the term is there and 0 where it is not."""

    def flight(self, beta):
        import numpy as np
        import pandas as pd
        rng = np.random.default_rng(7)
        anchors = pd.DataFrame({"id": range(8), "x_m": rng.uniform(-4, 4, 8), "y_m": rng.uniform(-4, 4, 8)}).set_index("id")
        off = rng.normal(0, 0.07, 8)
        rows = []
        for a in range(8):
            for b in range(8):
                if a == b:
                    continue
                sep = min(max(float(np.hypot(*(anchors.loc[b] - anchors.loc[a]))), 2.4), 8.7)
                m = off[b] - off[a] + beta * (0.15 - 0.025 * sep) * (1 if a < b else -1)
                for r in m + rng.normal(0, 0.1, 41):
                    rows.append((a, b, r))
        return pd.DataFrame(rows, columns=["idA", "idB", "r"]), anchors

    def test_recovers_beta(self):
        sys.path.insert(0, os.path.join(REPO, "scripts", "channel"))
        import fit_persistent as fp
        for beta in (1.0, 0.0):
            td, an = self.flight(beta)
            b, half, n = fp.sep_transfer(td, an, 0.15, -0.025, 2.4, 8.7)
            self.assertEqual(n, 56)
            self.assertLess(abs(b - beta), max(half, 0.05), (beta, b, half))
            self.assertLess(half, 0.3)

    def test_a_ring_is_not_separable(self):
        sys.path.insert(0, os.path.join(REPO, "scripts", "channel"))
        import fit_persistent as fp
        td, an = self.flight(1.0)
        ring = td[((td.idB - td.idA) % 8) == 1]  # a TDoA2 ring: as many pairs as anchors
        self.assertIsNone(fp.sep_transfer(ring, an, 0.15, -0.025, 2.4, 8.7))


class TwrTailLaw(unittest.TestCase):
    """The TWR error law's fit (the preset's sigma_twr_m and err_twr_*) recovers a known law."""

    def test_recovers_a_drawn_law(self):
        sys.path.insert(0, os.path.join(REPO, "scripts", "channel"))
        import numpy as np
        import fit_persistent as fp
        rng = np.random.default_rng(11)
        n, mu, s, w, b = 20000, -0.05, 0.07, 0.25, 0.3
        x = mu + s * rng.standard_normal(n) + np.where(rng.random(n) < w, rng.exponential(b, n), 0.0)
        law = fp.twr_tail_law(x)
        self.assertAlmostEqual(law["core_mean_m"], mu, delta=0.005)
        self.assertAlmostEqual(law["sigma_m"], s, delta=0.005)
        self.assertAlmostEqual(law["tail_fraction"], w, delta=0.03)
        self.assertAlmostEqual(law["tail_mean_m"], b, delta=0.03)
        self.assertLess(law["ks"], 0.015)
        self.assertGreater(law["ks_gauss"], 0.1)

    def test_a_gaussian_has_no_tail_to_speak_of(self):
        sys.path.insert(0, os.path.join(REPO, "scripts", "channel"))
        import numpy as np
        import fit_persistent as fp
        x = 0.16 * np.random.default_rng(5).standard_normal(20000)
        law = fp.twr_tail_law(x)
        self.assertLess(law["tail_fraction"] * law["tail_mean_m"], 0.01)
        self.assertAlmostEqual(law["sd_m"], 0.16, delta=0.005)
