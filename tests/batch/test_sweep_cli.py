"""scripts/sweep.sh end to end with the real swarmulator-batch: bad input, shards,
merge, resume after kill -9. Short runs (duration_s of a few seconds)."""
import csv
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

REPO = os.environ.get("UWBSIM_REPO") or os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SWEEP = os.path.join(REPO, "scripts", "sweep.sh")
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
MERGE = os.path.join(REPO, "scripts", "sweep", "merge.py")
COMPARE = os.path.join(REPO, "scripts", "sweep", "compare.py")
SMALL = ["--axis", "agents=1..3", "--axis", "ranging_hz=2:20:3", "--seeds", "2", "--set", "duration_s=3"]


def run(args, **kw):
    return subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=240, **kw)


def sweep(*args):
    return run([SWEEP, "--quiet"] + list(args))


def rows(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


class SweepTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="uwbsim-sweep-test.")
        self.addCleanup(shutil.rmtree, self.dir, True)

    def path(self, name):
        return os.path.join(self.dir, name)

    def assertSame(self, a, b):
        r = run([PY, COMPARE, a, b])
        self.assertEqual(r.returncode, 0, r.stderr)


class Contract(SweepTest):
    def test_table_columns_and_rows(self):
        out = self.path("t.csv")
        r = sweep(*SMALL, "--out", out, "--jobs", "2")
        self.assertEqual(r.returncode, 0, r.stderr)
        t = rows(out)
        self.assertEqual(t[0], ["agents", "ranging_hz", "seed", "rmse_m", "nees", "rejected_updates", "wall_s", "trace_hash"])
        self.assertEqual(len(t), 1 + 18)
        self.assertEqual({tuple(x[:3]) for x in t[1:]},
                         {(a, f, s) for a in "123" for f in ("2", "11", "20") for s in "12"})
        for x in t[1:]:
            self.assertGreater(float(x[3]), 0)
            self.assertEqual(len(x[7]), 16)
            int(x[7], 16)
        self.assertTrue(os.path.exists(out + ".meta.json"))

    def test_print_jobs(self):
        r = sweep("--axis", "scheme=simple,cicu", "--axis", "agents=2..3", "--seeds", "2", "--print-jobs")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout.splitlines(), ["scheme,agents,seed", "simple,2,1", "simple,2,2", "simple,3,1", "simple,3,2",
                                                 "cicu,2,1", "cicu,2,2", "cicu,3,1", "cicu,3,2"])

    def test_grid_file_equals_axes(self):
        g = self.path("g.grid")
        with open(g, "w") as f:
            f.write("axis agents = 1..3\naxis ranging_hz = 2:20:3\nseeds = 2\nset duration_s = 3\n")
        a = sweep("--grid", g, "--print-jobs")
        b = sweep(*SMALL, "--print-jobs")
        self.assertEqual(a.returncode, 0, a.stderr)
        self.assertEqual(a.stdout, b.stdout)


class BadInput(SweepTest):
    def setUp(self):
        super().setUp()
        self.out = self.path("existing.csv")
        r = sweep("--axis", "agents=1..2", "--seeds", "1", "--set", "duration_s=2", "--out", self.out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.before = {p: digest(self.path(p)) for p in os.listdir(self.dir)}

    def expect_bad(self, args, words, out=None):
        r = sweep(*args, "--out", out or self.out)
        self.assertEqual(r.returncode, 2, f"{args}: {r.stderr}")
        self.assertTrue(r.stderr.startswith("sweep:") or "usage" in r.stderr, r.stderr)
        for w in words:
            self.assertIn(w, r.stderr, args)
        after = {p: digest(self.path(p)) for p in os.listdir(self.dir)}
        self.assertEqual(after, self.before, f"{args} changed the directory")

    def test_bad_axes_and_shards(self):
        cases = [
            (["--axis", "agnts=1..3", "--seeds", "2"], ["agnts", "unknown preference", "agents"]),
            (["--axis", "agents=", "--seeds", "2"], ["no values"]),
            (["--axis", "agents", "--seeds", "2"], ["not an axis"]),
            (["--axis", "agents=1,,3", "--seeds", "2"], ["empty value"]),
            (["--axis", "agents=3..1", "--seeds", "2"], ["3..1", "greater"]),
            (["--axis", "ranging_hz=2:20:0", "--seeds", "2"], ["2:20:0", "n >= 1"]),
            (["--axis", "agents=1..2", "--seeds", "2", "--shard", "3/2"], ["3/2", "1 <= K <= N"]),
            (["--axis", "agents=1..2", "--seeds", "2", "--shard", "0/2"], ["0/2"]),
            (["--axis", "agents=1..2", "--seeds", "0"], ["--seeds"]),
            (["--axis", "agents=0..2", "--seeds", "1"], ["agents=0", "out of range"]),
            (["--axis", "scheme=simple,best", "--seeds", "1"], ["scheme", "best"]),
            (["--axis", "agents=1..2"], ["no seeds"]),
            (["--seeds", "2"], ["no axis"]),
            (["--axis", "agents=1..2", "--seeds", "1", "--set", "duration_s=-1"], ["duration_s"]),
            (["--axis", "agents=1..2", "--seeds", "1", "--bogus"], ["--bogus"]),
            (["--axis", "agents=1..2", "--seeds", "1", "--conf", "/nonexistent.xml"], ["/nonexistent.xml"]),
        ]
        for args, words in cases:
            with self.subTest(args=args):
                self.expect_bad(args, words, out=self.path("new.csv"))
                self.expect_bad(args, words)

    def test_existing_table_needs_resume(self):
        self.expect_bad(["--axis", "agents=1..2", "--seeds", "1", "--set", "duration_s=2"], ["exists", "--resume"])

    def test_resume_on_another_grid(self):
        base = ["--seeds", "1", "--set", "duration_s=2", "--resume"]
        self.expect_bad(["--axis", "agents=1..3"] + base, ["another grid", "axes"])
        self.expect_bad(["--axis", "agents=1..2", "--seeds", "2", "--set", "duration_s=2", "--resume"], ["another grid", "seeds"])
        self.expect_bad(["--axis", "agents=1..2", "--seeds", "1", "--set", "duration_s=3", "--resume"], ["another grid", "set"])
        self.expect_bad(["--axis", "ranging_hz=2,4", "--axis", "agents=1..2"] + base, ["another grid"])
        self.expect_bad(["--axis", "agents=1..2", "--shard", "1/2"] + base, ["another grid", "shard"])
        # Without its description file the table's own rows decide.
        os.unlink(self.out + ".meta.json")
        self.before = {p: digest(self.path(p)) for p in os.listdir(self.dir)}
        self.expect_bad(["--axis", "agents=2..3"] + base, ["agents=1", "not in this grid"])
        self.expect_bad(["--axis", "ranging_hz=2,4", "--axis", "agents=1..2"] + base, ["columns"])

    def test_resume_of_a_complete_table_changes_nothing(self):
        r = sweep("--axis", "agents=1..2", "--seeds", "1", "--set", "duration_s=2", "--out", self.out, "--resume")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("already", r.stderr)
        self.assertEqual({p: digest(self.path(p)) for p in os.listdir(self.dir)}, self.before)


class Shards(SweepTest):
    def test_merged_shards_equal_one_run(self):
        one = self.path("one.csv")
        self.assertEqual(sweep(*SMALL, "--out", one, "--jobs", "2").returncode, 0)
        parts = []
        for k in (1, 2, 3, 4):
            p = self.path(f"shard{k}.csv")
            r = sweep(*SMALL, "--shard", f"{k}/4", "--out", p, "--jobs", "1")
            self.assertEqual(r.returncode, 0, r.stderr)
            parts.append(p)
        keys = [{tuple(x[:3]) for x in rows(p)[1:]} for p in parts]
        self.assertEqual(sum(map(len, keys)), 18)
        self.assertEqual(len(set().union(*keys)), 18)  # disjoint and covering
        merged = self.path("merged.csv")
        r = run([PY, MERGE, "--out", merged] + parts)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertSame(merged, one)
        t = rows(merged)
        grid_order = [tuple(x.split(",")) for x in sweep(*SMALL, "--print-jobs").stdout.splitlines()[1:]]
        self.assertEqual([tuple(x[:3]) for x in t[1:]], grid_order)  # sorted in grid order
        # A missing shard, or a shard of another grid, is refused.
        r = run([PY, MERGE, "--out", self.path("m2.csv")] + parts[:3])
        self.assertEqual(r.returncode, 2)
        self.assertIn("missing", r.stderr)
        self.assertFalse(os.path.exists(self.path("m2.csv")))
        other = self.path("other.csv")
        self.assertEqual(sweep("--axis", "agents=1..3", "--axis", "ranging_hz=2:20:3", "--seeds", "2", "--set", "duration_s=4",
                               "--shard", "4/4", "--out", other).returncode, 0)
        r = run([PY, MERGE, "--out", self.path("m3.csv")] + parts[:3] + [other])
        self.assertEqual(r.returncode, 2)
        self.assertIn("another grid", r.stderr)

    def test_more_shards_than_runs(self):
        p = self.path("s.csv")
        r = sweep("--axis", "agents=1..2", "--seeds", "1", "--set", "duration_s=2", "--shard", "5/5", "--out", p)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(rows(p)), 1)  # the header only


class Resume(SweepTest):
    GRID = ["--axis", "agents=2..6", "--axis", "ranging_hz=2:20:3", "--seeds", "4", "--set", "duration_s=5"]

    def test_kill_9_then_resume_equals_uninterrupted(self):
        full = self.path("full.csv")
        r = sweep(*self.GRID, "--out", full, "--jobs", "2")
        self.assertEqual(r.returncode, 0, r.stderr)
        total = len(rows(full)) - 1
        self.assertEqual(total, 60)

        out = self.path("killed.csv")
        p = subprocess.Popen([SWEEP, "--quiet"] + self.GRID + ["--out", out, "--jobs", "2"], cwd=REPO,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        deadline = time.time() + 120
        n = 0
        while time.time() < deadline and p.poll() is None:
            if os.path.exists(out):
                with open(out) as f:
                    n = sum(1 for _ in f) - 1
                if n >= 10:
                    break
            time.sleep(0.005)
        self.assertIsNone(p.poll(), "the sweep ended before it could be killed")
        os.kill(p.pid, signal.SIGKILL)  # sweep.sh has become the runner itself (exec)
        p.wait()
        left = len(rows(out)) - 1
        self.assertGreaterEqual(left, 10)
        self.assertLess(left, total)

        r = sweep(*self.GRID, "--out", out, "--jobs", "2", "--resume")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn(f"{left} of {total} runs done", r.stderr)
        t = rows(out)
        self.assertEqual(len(t) - 1, total)
        self.assertEqual(len({tuple(x[:3]) for x in t[1:]}), total)  # nothing run twice
        self.assertSame(out, full)

    def test_torn_last_row_is_repaired(self):
        full = self.path("full.csv")
        g = ["--axis", "agents=1..3", "--seeds", "3", "--set", "duration_s=2"]
        self.assertEqual(sweep(*g, "--out", full).returncode, 0)
        torn = self.path("torn.csv")
        with open(full) as f:
            lines = f.readlines()
        with open(torn, "w") as f:
            f.writelines(lines[:4])
            f.write(lines[4][:12])  # killed in the middle of a write
        shutil.copy(full + ".meta.json", torn + ".meta.json")
        r = sweep(*g, "--out", torn, "--resume")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("partial last row", r.stderr)
        self.assertSame(torn, full)

    def test_resume_without_a_table_starts_it(self):
        out = self.path("new.csv")
        r = sweep("--axis", "agents=1..2", "--seeds", "1", "--set", "duration_s=2", "--out", out, "--resume")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(rows(out)), 3)


if __name__ == "__main__":
    unittest.main()
