"""The reality gap's KS statistics (scripts/realflight/reality_gap.py): the KS from 1..99 % quantiles
matches the exact one of two normals, and its null (self_ks) is near 0 for white noise and near the
expected value when each seed carries a persistent offset."""
import os
import sys
import tempfile
import unittest

import numpy as np
from scipy import stats

REPO = os.environ.get("UWBSIM_REPO", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
sys.path.insert(0, os.path.join(REPO, "scripts", "realflight"))
import reality_gap as rg  # noqa: E402


def quantiles(x):
    return list(np.quantile(x, rg.P))


class Ks(unittest.TestCase):
    def test_shifted_normals(self):
        rng = np.random.default_rng(3)
        a = quantiles(rng.normal(0.0, 0.1, 20000))
        b = [quantiles(rng.normal(0.05, 0.1, 20000))]
        exact = 2 * stats.norm.cdf(0.25) - 1  # sup |F_a - F_b| for a shift of half a sigma
        self.assertAlmostEqual(rg.ks(a, b), exact, delta=0.02)


class SelfKs(unittest.TestCase):
    def test_white_noise_scores_near_zero(self):
        rng = np.random.default_rng(4)
        q = [quantiles(rng.normal(0, 0.1, 3000)) for _ in range(40)]
        null = rg.self_ks(q)
        self.assertEqual(len(null), 40)
        self.assertLess(np.median(null), 0.04)

    def test_a_persistent_offset_per_seed_raises_it(self):
        # each seed: noise 0.1 m around its own offset of sd 0.1 m; one seed against the others pooled
        # is N(o, 0.1^2) against N(0, 0.1^2 + 0.1^2): KS well above white noise's
        rng = np.random.default_rng(5)
        q = [quantiles(rng.normal(rng.normal(0, 0.1), 0.1, 3000)) for _ in range(100)]
        null = np.array(rg.self_ks(q))
        x = np.linspace(-1, 1, 4001)
        draws = []
        for o in rng.normal(0, 0.1, 4000):
            draws.append(np.max(np.abs(stats.norm.cdf(x, o, 0.1) - stats.norm.cdf(x, 0, np.sqrt(0.02)))))
        self.assertAlmostEqual(np.median(null), np.median(draws), delta=0.03)
        self.assertGreater(np.median(null), 0.1)


class Calibration(unittest.TestCase):
    """--calibration PATTERN: one file per flight ({flight} in the pattern), each checked before any run."""

    def run_gap(self, data, pattern):
        import subprocess
        with tempfile.TemporaryDirectory() as out:
            return subprocess.run([sys.executable, os.path.join(REPO, "scripts", "realflight", "reality_gap.py"), "--data", data,
                                   "--out", out, "--seeds", "1", "--calibration", pattern, "--binary", "/no/such/binary"],
                                  capture_output=True, text=True)

    def test_a_pattern_without_the_flight_exits_2(self):
        with tempfile.TemporaryDirectory() as data:
            p = self.run_gap(data, "conf/errors/calibration/one.csv")
            self.assertEqual(p.returncode, 2, p.stderr)
            self.assertIn("{flight}", p.stderr)

    def test_a_missing_calibration_exits_2_naming_it(self):
        with tempfile.TemporaryDirectory() as data:
            for f in rg.FLIGHTS:
                os.makedirs(os.path.join(data, f))
            p = self.run_gap(data, os.path.join(data, "{flight}.csv"))
            self.assertEqual(p.returncode, 2, p.stderr)
            self.assertIn(os.path.join(data, "const3-tdoa2-obs-log1.csv"), p.stderr)

    def test_the_committed_calibrations_exist_for_both_flights(self):
        for f in rg.FLIGHTS:
            for suffix in ("", "_pairs"):
                self.assertTrue(os.path.isfile(os.path.join(REPO, "conf", "errors", "calibration", f + suffix + ".csv")), f)


if __name__ == "__main__":
    unittest.main()
