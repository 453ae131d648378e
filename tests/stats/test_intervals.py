"""Tests of scripts/stats/intervals.py: the intervals every results table quotes."""
import os
import sys
import unittest

import numpy as np

REPO = os.environ.get("UWBSIM_REPO", os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "scripts", "stats"))
import intervals as I  # noqa: E402


class Intervals(unittest.TestCase):
    def test_mean_interval_covers_the_true_mean_at_its_level(self):
        # 120 independent samples of 40 normal runs: a 95 % interval must cover the mean about 95 % of the time
        # (binomial SE 2 %; BCa at n = 40 is slightly liberal). An interval that were too narrow or shifted fails.
        rng = np.random.default_rng(7)
        hits = sum(I.interval(rng.normal(3.0, 1.0, 40), "mean").excludes(3.0) is False for _ in range(120))
        self.assertGreaterEqual(hits / 120, 0.88)
        self.assertLessEqual(hits / 120, 0.995)

    def test_median_interval_contains_the_sample_median_and_shrinks_with_runs(self):
        rng = np.random.default_rng(3)
        small, large = I.interval(rng.lognormal(0, 0.5, 30)), I.interval(rng.lognormal(0, 0.5, 300))
        for iv in (small, large):
            self.assertLessEqual(iv.low, iv.value)
            self.assertLessEqual(iv.value, iv.high)
        self.assertLess(large.high - large.low, 0.6 * (small.high - small.low))

    def test_paired_difference_sees_a_small_shift_the_unpaired_intervals_hide(self):
        rng = np.random.default_rng(11)
        a = rng.lognormal(0, 0.6, 200)  # seed-to-seed spread far larger than the shift
        b = a * 1.03 + rng.normal(0, 0.005, 200)
        d = I.paired_difference(a, b)
        self.assertEqual(I.ranking_verdict(d), "<")
        ia, ib = I.interval(a), I.interval(b)
        self.assertTrue(ia.high > ib.low and ib.high > ia.low, "the side-by-side intervals overlap")
        r = I.paired_ratio(a, b)
        self.assertLess(r.high, 1.0)

    def test_no_ranking_without_a_difference(self):
        rng = np.random.default_rng(5)
        a = rng.normal(1, 0.2, 200)
        b = a[rng.permutation(200)] + rng.normal(0, 0.01, 200)  # same law, no shift
        self.assertEqual(I.ranking_verdict(I.paired_difference(a, b)), "~")
        self.assertEqual(I.ranking_verdict(I.paired_difference(a, a)), "~")

    def test_reproducible(self):
        v = np.random.default_rng(1).normal(0, 1, 50)
        self.assertEqual(I.interval(v), I.interval(v))

    def test_bad_input_is_an_error(self):
        with self.assertRaisesRegex(ValueError, "non-finite"):
            I.interval([1.0, float("nan"), 2.0])
        with self.assertRaisesRegex(ValueError, "same seeds"):
            I.paired_difference([1, 2, 3], [1, 2])
        with self.assertRaisesRegex(ValueError, "at least 2"):
            I.interval([1.0])
        with self.assertRaisesRegex(ValueError, "stat must be"):
            I.interval([1.0, 2.0], "mode")

    def test_nees_band_is_the_spec_band(self):
        lo, hi = I.nees_band(30)
        self.assertAlmostEqual(lo, 1.35, places=2)
        self.assertAlmostEqual(hi, 2.78, places=2)


if __name__ == "__main__":
    unittest.main()
