"""scripts/realflight/link_blocking.py: its prism test gives the channel's answers (the cases of
tests/radio/channel/test_channel.cpp ChannelPrism), and on a tiny flight written here it finds the
blocked anchor in 3-D but not the one above the obstacle, and splits the residuals by it."""
import contextlib
import io
import json
import os
import sys
import tempfile
import unittest

REPO = os.environ.get("UWBSIM_REPO", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
sys.path.insert(0, os.path.join(REPO, "scripts", "realflight"))
import link_blocking as lb  # noqa: E402

RING = [(-1, -0.5), (1, -0.5), (1, 0.5), (-1, 0.5), (-1, -0.5)]


def prism(zb, zt):
    return {"name": "metal", "ring": RING, "zb": zb, "zt": zt}


class Prism(unittest.TestCase):
    def test_over_under_side(self):
        p = prism(1.0, 2.0)
        self.assertTrue(lb.meets_prism(p, (0, -2, 1.5), (0, 2, 1.5)))
        self.assertFalse(lb.meets_prism(p, (0, -2, 2.5), (0, 2, 3.0)))
        self.assertFalse(lb.meets_prism(p, (0, -2, 0.5), (0, 2, 0.2)))
        self.assertTrue(lb.meets_prism(p, (0, -2, 0.0), (0, 2, 4.0)))
        self.assertTrue(lb.meets_prism(p, (0, 0, 0), (0, 0, 3)))  # vertical, inside the footprint
        self.assertFalse(lb.meets_prism(p, (0, 0, 2.5), (0, 0, 3)))

    def test_exact_edges_and_corner(self):
        self.assertTrue(lb.meets_prism(prism(0.0, 1.5), (0, -2, 0), (0, 2, 4)))
        self.assertFalse(lb.meets_prism(prism(0.0, 1.4999999999), (0, -2, 0), (0, 2, 4)))
        self.assertTrue(lb.meets_prism(prism(0.0, 1.0), (0, -1.5, 0), (2, 0.5, 2)))  # corner at the top
        self.assertFalse(lb.meets_prism(prism(0.0, 0.99), (0, -1.5, 0), (2, 0.5, 2)))

    def test_tall_prism_is_the_2d_test(self):
        import random
        r = random.Random(5)
        for _ in range(3000):
            a = (r.uniform(-3, 3), r.uniform(-1, 1), r.uniform(-2, 2))
            b = (r.uniform(-3, 3), r.uniform(-1, 1), r.uniform(-2, 2))
            self.assertEqual(lb.meets_prism(prism(-1e6, 1e6), a, b), lb.meets_2d(RING, a[:2], b[:2]))


class Flight(unittest.TestCase):
    def test_blocked_anchor_and_split(self):
        d = tempfile.mkdtemp(prefix="lb_")
        # Tag hovering at (0, -2, 1); anchor 0 behind a 1 m box at 0.5 m height, anchor 1 behind it at 3 m.
        with open(os.path.join(d, "anchors.csv"), "w") as f:
            f.write("id,x_m,y_m,z_m,qx,qy,qz,qw\n0,0,2,0.5,0,0,0,1\n1,0.2,2,3.0,0,0,0,1\n2,3,-2,1.0,0,0,0,1\n")
        with open(os.path.join(d, "obstacles.csv"), "w") as f:
            f.write("obstacle,corner,x_m,y_m,z_bottom_m,z_top_m\n")
            for k, (x, y) in enumerate(RING[:-1]):
                f.write(f"metal,{k},{x},{y},0.0,1.0\n")
        with open(os.path.join(d, "gt_pose.csv"), "w") as f:
            f.write("t_s,x_m,y_m,z_m,qx,qy,qz,qw\n0,0,-2,1,0,0,0,1\n10,0,-2,1,0,0,0,1\n")
        tag = (0 - 0.01245, -2 + 0.00127, 1 + 0.0908)
        import math

        def dist(a):
            return math.dist(tag, a)
        a0, a1, a2 = (0, 2, 0.5), (0.2, 2, 3.0), (3, -2, 1.0)
        with open(os.path.join(d, "tdoa.csv"), "w") as f:
            f.write("t_s,idA,idB,tdoa_m\n")
            for k in range(40):
                e = 0.3 + 0.01 * (k % 5)  # pair 2-0: the blocked link reads 0.3 m long
                f.write(f"{1 + 0.1 * k:.2f},2,0,{dist(a0) - dist(a2) + e:.6f}\n")
                f.write(f"{1.05 + 0.1 * k:.2f},2,1,{dist(a1) - dist(a2) + 0.01 * (k % 3):.6f}\n")
        out = os.path.join(d, "b.json")
        sys.argv = ["link_blocking.py", "--flight", d, "--json", out]
        with contextlib.redirect_stdout(io.StringIO()):
            lb.main()
        j = json.load(open(out))
        self.assertEqual(j["anchors"]["0"]["blocked_3d"], {"metal": 1.0})
        self.assertEqual(j["anchors"]["1"]["blocked_3d"], {})  # over the box in 3-D
        self.assertEqual(j["anchors"]["1"]["blocked_2d"], {"metal": 1.0})  # behind its footprint in 2-D
        b = j["pairs"]["2-0"]["b_blocked"]["metal"]
        self.assertEqual(b["n"], 40)
        self.assertAlmostEqual(b["median_m"], 0.32, places=5)
        self.assertEqual(j["pairs"]["2-1"]["clean"]["n"], 40)


if __name__ == "__main__":
    unittest.main()
