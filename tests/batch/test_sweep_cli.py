"""scripts/sweep.sh end to end with the real swarmulator-batch: bad input, shards,
merge, resume after kill -9. Short runs (duration_s of a few seconds)."""
import csv
import hashlib
import json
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
        self.assertEqual(t[0], ["agents", "ranging_hz", "seed", "rmse_m", "nees", "rejected_updates", "wall_s", "trace_hash",
                                "status", "row_crc"])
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
            (["--seeds", "2", "--set", "agents=0"], ["agents", "out of range"]),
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


class Integrity(SweepTest):
    """Issue 14 items 2, 9-12: one sweep per table, rows validated on resume and merge, every
    input file in the table's identity, clear errors for unwritable tables, seeds without an axis."""
    GRID = ["--axis", "agents=1..3", "--seeds", "2", "--set", "duration_s=2"]

    def test_seeds_without_an_axis_run_the_scenario(self):
        out = self.path("seeds.csv")
        r = sweep("--seeds", "5", "--set", "duration_s=1", "--set", "agents=2", "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        t = rows(out)
        self.assertEqual(t[0][:2], ["seed", "rmse_m"])
        self.assertEqual(sorted(x[0] for x in t[1:]), ["1", "2", "3", "4", "5"])

    def test_a_second_sweep_on_the_same_table_is_refused(self):
        out = self.path("t.csv")
        long_grid = ["--axis", "agents=6..8", "--seeds", "3", "--set", "duration_s=1500"]  # ~1 s per run
        p = subprocess.Popen([SWEEP, "--quiet"] + long_grid + ["--out", out, "--jobs", "1", "--resume"], cwd=REPO,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        try:
            deadline = time.time() + 60
            while time.time() < deadline and not os.path.exists(out):
                time.sleep(0.01)
            r = sweep(*long_grid, "--out", out, "--jobs", "1", "--resume")
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn("another sweep is writing this table", r.stderr)
            self.assertIsNone(p.poll(), "the first sweep ended before the second one tried")
        finally:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
        # Once the first is gone the lock is free: resume completes the table, each run once.
        r = sweep(*long_grid, "--out", out, "--jobs", "2", "--resume")
        self.assertEqual(r.returncode, 0, r.stderr)
        t = rows(out)
        self.assertEqual(len(t) - 1, 9)
        self.assertEqual(len({tuple(x[:2]) for x in t[1:]}), 9)
        self.assertEqual(run([PY, COMPARE, out, out]).returncode, 0)

    def test_resume_drops_and_reruns_invalid_rows_and_refuses_duplicates(self):
        full = self.path("full.csv")
        self.assertEqual(sweep(*self.GRID, "--out", full).returncode, 0)
        bad = self.path("bad.csv")
        t = rows(full)
        t[1][3] = "garbage"           # rmse_m
        t[2][4] = "nan"               # nees
        t[3][3] = ""                  # empty
        t[4][6] = "0" * 16            # a changed (valid-looking) hash: the row CRC tells
        with open(bad, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows(t)
        shutil.copy(full + ".meta.json", bad + ".meta.json")
        r = run([PY, MERGE, "--out", self.path("m.csv"), bad])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("invalid row", r.stderr)
        self.assertFalse(os.path.exists(self.path("m.csv")))
        r = sweep(*self.GRID, "--out", bad, "--resume")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("dropping invalid row", r.stderr)
        self.assertSame(bad, full)
        # A duplicated row: refused by resume, merge and compare.
        dup = self.path("dup.csv")
        with open(full) as f:
            lines = f.readlines()
        with open(dup, "w") as f:
            f.writelines(lines + lines[1:2])
        shutil.copy(full + ".meta.json", dup + ".meta.json")
        r = sweep(*self.GRID, "--out", dup, "--resume")
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("appears twice", r.stderr)
        self.assertEqual(run([PY, MERGE, "--out", self.path("m.csv"), dup]).returncode, 2)
        self.assertEqual(run([PY, MERGE, "--out", self.path("m.csv"), full, full]).returncode, 2)
        self.assertEqual(run([PY, COMPARE, dup, full]).returncode, 2)

    def test_an_input_file_edited_before_resume_is_another_grid(self):
        traj = self.path("traj.txt")
        with open(traj, "w") as f:
            f.write("0 0 0\n10 2 0\n20 2 2\n30 0 0\n")
        g = ["--axis", "agents=1..2", "--seeds", "2", "--set", "duration_s=2", "--set", f"trajectory_file={traj}"]
        out = self.path("t.csv")
        self.assertEqual(sweep(*g, "--out", out).returncode, 0)
        with open(traj, "a") as f:
            f.write("40 1 1\n")
        r = sweep(*g, "--out", out, "--resume")
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn(f"input {traj}", r.stderr)
        with open(out + ".meta.json") as f:
            self.assertIn(traj, json.load(f)["inputs"])

    def one_job_for_the_batch(self):
        """swarmulator-batch (skipped when ctest did not name it) and a one-run job table."""
        batch = os.environ.get("SWARMULATOR_BATCH")
        if not batch:
            self.skipTest("SWARMULATOR_BATCH not set (ctest sets it)")
        jobs = self.path("jobs.csv")
        with open(jobs, "w") as f:
            f.write("agents,seed\n1,1\n")
        return batch, jobs

    def test_batch_conf_directory_is_bad_input(self):
        # Item 6: swarmulator-batch --conf DIRECTORY ended with exit 1 "internal error: basic_filebuf::underflow".
        batch, jobs = self.one_job_for_the_batch()
        r = run([batch, "--jobs", jobs, "--conf", "conf", "--out", self.path("r.csv")])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("conf: is a directory, not a preferences file", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertFalse(os.path.exists(self.path("r.csv")))

    def test_batch_runs_from_any_folder_and_says_which_option_is_unknown(self):
        # Item 16: without --conf the batch finds the source tree's preferences from its own location;
        # item 17: an unknown option names what is expected in English.
        batch, jobs = self.one_job_for_the_batch()
        r = subprocess.run([os.path.abspath(batch), "--jobs", jobs, "--check"], cwd=self.dir,
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("1 jobs OK", r.stdout + r.stderr)
        r = subprocess.run([os.path.abspath(batch), "--bogus"], cwd=self.dir, capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("(expected an option listed by --help)", r.stderr)

    def test_diverged_runs_are_rows_with_a_status(self):
        out = self.path("t.csv")
        r = sweep("--axis", "att_kd=100,5000", "--seeds", "1", "--set", "duration_s=3", "--set", "agents=1", "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        t = {x[0]: dict(zip(rows(out)[0], x)) for x in rows(out)[1:]}
        self.assertEqual(t["100"]["status"], "ok")
        self.assertEqual(t["5000"]["status"], "diverged")
        self.assertEqual((t["5000"]["rmse_m"], t["5000"]["nees"]), ("", ""))
        with open(out) as f:
            self.assertNotIn("nan", f.read().lower())

    def test_unwritable_tables_are_clear_errors(self):
        r = sweep(*self.GRID, "--out", self.dir)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("is a directory", r.stderr)
        self.assertNotIn("exists", r.stderr)
        ro = self.path("ro")
        os.mkdir(ro)
        if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", ro]).returncode != 0:
            self.skipTest("cannot mount a read-only file system (not root)")
        try:
            self.assertEqual(sweep(*self.GRID, "--out", os.path.join(ro, "t.csv")).returncode, 0)
            subprocess.run(["mount", "-o", "remount,ro", ro], check=True)
            for extra in ([], ["--resume"]):
                r = sweep(*self.GRID, "--out", os.path.join(ro, "t.csv"), *extra)
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertNotIn("Traceback", r.stderr)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            r = sweep(*self.GRID, "--out", os.path.join(ro, "new.csv"))
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn("not writable", r.stderr)
        finally:
            subprocess.run(["umount", ro])


class Integrity24(SweepTest):
    """Issue 24 item 4: write errors are exit 3 naming the file and the system's reason, and leave no
    lock file; a table or description that is not one is a message naming the file and line (exit 2),
    never a traceback; merge.py does not replace a table silently."""
    GRID = ["--axis", "agents=1..2", "--seeds", "2", "--set", "duration_s=1"]

    def full_disk(self):
        """A 64 KB tmpfs filled to the last block (root only: skipped otherwise)."""
        d = self.path("full")
        os.mkdir(d)
        if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", d]).returncode != 0:
            self.skipTest("cannot mount a tmpfs (not root)")
        self.addCleanup(subprocess.run, ["umount", d])
        subprocess.run(["dd", "if=/dev/zero", f"of={d}/fill", "bs=1k", "count=200"], capture_output=True)
        return d

    def test_batch_write_error_is_exit_3_with_the_path_and_reason(self):
        batch = os.environ.get("SWARMULATOR_BATCH")
        if not batch:
            self.skipTest("SWARMULATOR_BATCH not set (ctest sets it)")
        jobs = self.path("jobs.csv")
        with open(jobs, "w") as f:
            f.write("agents,seed,duration_s\n" + "".join(f"1,{s},0.05\n" for s in range(1, 41)))
        out = self.path("r.csv")

        def limit():  # a file-size limit fails write() with EFBIG exactly as a full disk fails with ENOSPC
            import resource
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (1500, resource.RLIM_INFINITY))

        r = subprocess.run([batch, "--jobs", jobs, "--out", out, "--threads", "1"], capture_output=True, text=True,
                           timeout=120, preexec_fn=limit)
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertIn(out, r.stderr)
        self.assertIn("File too large", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)

    def test_sweep_and_merge_write_errors_are_exit_3_and_leave_no_lock(self):
        shard = self.path("s.csv")
        self.assertEqual(sweep(*self.GRID, "--out", shard).returncode, 0)
        full = self.full_disk()
        t = os.path.join(full, "t.csv")
        r = sweep(*self.GRID, "--out", t)
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertIn(t, r.stderr)
        self.assertNotIn("Traceback", r.stderr)
        self.assertEqual(sorted(os.listdir(full)), ["fill"])  # no table, no description, no lock, no temporary
        m = os.path.join(full, "m.csv")
        r = run([PY, MERGE, "--out", m, shard])
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertIn(m, r.stderr)
        self.assertEqual(sorted(os.listdir(full)), ["fill"])

    def test_a_finished_sweep_leaves_no_lock(self):
        out = self.path("t.csv")
        self.assertEqual(sweep(*self.GRID, "--out", out).returncode, 0)
        self.assertFalse(os.path.exists(out + ".lock"))
        r = sweep(*self.GRID, "--out", out, "--resume")  # nothing to do
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertFalse(os.path.exists(out + ".lock"))
        self.assertEqual(sorted(os.listdir(self.dir)), ["t.csv", "t.csv.meta.json"])

    def test_broken_tables_and_descriptions_are_messages_not_tracebacks(self):
        good = self.path("good.csv")
        self.assertEqual(sweep(*self.GRID, "--out", good).returncode, 0)
        with open(good, "rb") as f:
            lines = f.read().splitlines(keepends=True)
        with open(good + ".meta.json") as f:
            meta = json.load(f)

        def table(name, body, meta_text=None):
            p = self.path(name)
            with open(p, "wb") as f:
                f.write(body)
            with open(p + ".meta.json", "w") as f:
                f.write(meta_text if meta_text is not None else json.dumps(meta))
            return p

        latin1 = table("latin1.csv", b"".join(lines[:2] + [lines[2].replace(b",ok,", b",ok\xe9,")] + lines[3:]))
        huge = table("huge.csv", b"".join(lines) + b"1," + b"9" * 140000 + b",x\n")
        listed = table("list.csv", b"".join(lines), "[1, 2]\n")
        axes5 = table("axes5.csv", b"".join(lines), json.dumps(dict(meta, axes=5)))
        cases = [(latin1, f"{latin1}:3"), (huge, f"{huge}:{len(lines) + 1}"),
                 (listed, f"{listed}.meta.json"), (axes5, f"{axes5}.meta.json")]
        for path, where in cases:
            before = digest(path)
            for cmd in ([PY, MERGE, "--out", self.path("m.csv"), path], [PY, COMPARE, path, good],
                        [SWEEP, "--quiet", *self.GRID, "--out", path, "--resume"]):
                if cmd[1] == COMPARE and path in (listed, axes5):
                    continue  # compare reads no description
                r = run(cmd)
                self.assertEqual(r.returncode, 2, f"{cmd}: {r.stderr}")
                self.assertNotIn("Traceback", r.stderr, cmd)
                self.assertIn(where, r.stderr, cmd)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertFalse(os.path.exists(self.path("m.csv")))
                self.assertEqual(digest(path), before)
                self.assertFalse(os.path.exists(path + ".lock"))

    def test_merge_never_replaces_a_table_silently(self):
        shard = self.path("s.csv")
        self.assertEqual(sweep(*self.GRID, "--out", shard).returncode, 0)
        out = self.path("m.csv")
        with open(out, "w") as f:
            f.write("my notes\n")
        r = run([PY, MERGE, "--out", out, shard])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("--force", r.stderr)
        with open(out) as f:
            self.assertEqual(f.read(), "my notes\n")
        r = run([PY, MERGE, "--force", "--out", out, shard])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertSame(out, shard)
        self.assertEqual(sorted(os.listdir(self.dir)), ["m.csv", "m.csv.meta.json", "s.csv", "s.csv.meta.json"])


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


class Oracle(SweepTest):
    """Issue 10: a table whose runs have oracle=on carries oracle_rmse_m, oracle_nees, oracle_rejected, bound_m and
    rmse_over_bound; the scheme's own columns are those of the same runs without the oracle; resume, merge and
    compare check the new fields like the others; tables without the oracle keep the old layout."""
    GRID = ["--axis", "scheme=cicu,pairwise", "--axis", "agents=1..3", "--seeds", "2", "--set", "duration_s=3"]
    ORACLE = ["oracle_rmse_m", "oracle_nees", "oracle_rejected", "bound_m", "rmse_over_bound"]

    def test_oracle_columns_beside_the_schemes_own(self):
        plain, on = self.path("plain.csv"), self.path("on.csv")
        self.assertEqual(sweep(*self.GRID, "--out", plain).returncode, 0)
        r = sweep(*self.GRID, "--set", "oracle=on", "--out", on, "--jobs", "2")
        self.assertEqual(r.returncode, 0, r.stderr)
        tp, to = rows(plain), rows(on)
        self.assertEqual(tp[0], ["scheme", "agents", "seed", "rmse_m", "nees", "rejected_updates", "wall_s", "trace_hash",
                                 "status", "row_crc"])
        self.assertEqual(to[0], ["scheme", "agents", "seed", "rmse_m", "nees", "rejected_updates"] + self.ORACLE +
                         ["wall_s", "trace_hash", "status", "row_crc"])
        with open(on + ".meta.json") as f:
            self.assertEqual(json.load(f)["results"], to[0][3:])
        p = {tuple(x[:3]): dict(zip(tp[0], x)) for x in tp[1:]}
        o = {tuple(x[:3]): dict(zip(to[0], x)) for x in to[1:]}
        self.assertEqual(set(p), set(o))
        self.assertEqual(len(o), 12)
        for k, row in o.items():
            with self.subTest(run=k):
                for c in ("rmse_m", "nees", "rejected_updates", "trace_hash", "status"):
                    self.assertEqual(row[c], p[k][c], c)  # the oracle never steers
                self.assertGreater(float(row["oracle_rmse_m"]), 0)
                self.assertGreater(float(row["bound_m"]), 0)
                self.assertGreater(float(row["oracle_nees"]), 0)
                self.assertAlmostEqual(float(row["rmse_over_bound"]), float(row["rmse_m"]) / float(row["bound_m"]), places=6)
        # One agent: the oracle is the agent's own filter (no ranges).
        one = o[("cicu", "1", "1")]
        self.assertAlmostEqual(float(one["oracle_rmse_m"]), float(one["rmse_m"]), places=6)
        # compare.py checks the oracle fields too: tables with and without them are not the same results
        self.assertEqual(run([PY, COMPARE, plain, on]).returncode, 1)
        self.assertSame(on, on)

    def test_oracle_as_an_axis_leaves_the_off_runs_empty(self):
        out = self.path("t.csv")
        r = sweep("--axis", "oracle=off,on", "--axis", "agents=2..3", "--seeds", "1", "--set", "duration_s=2", "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        t = rows(out)
        self.assertEqual(t[0][:3] + t[0][6:11], ["oracle", "agents", "seed"] + self.ORACLE)
        for x in t[1:]:
            d = dict(zip(t[0], x))
            self.assertEqual(all(d[c] != "" for c in self.ORACLE), d["oracle"] == "on", d)
            self.assertEqual(all(d[c] == "" for c in self.ORACLE), d["oracle"] == "off", d)

    def test_resume_merge_and_compare_check_the_oracle_fields(self):
        grid = self.GRID + ["--set", "oracle=on"]
        full = self.path("full.csv")
        self.assertEqual(sweep(*grid, "--out", full).returncode, 0)
        t = rows(full)
        col = {c: i for i, c in enumerate(t[0])}
        bad = self.path("bad.csv")
        t[1][col["bound_m"]] = "nan"
        t[2][col["oracle_rmse_m"]] = ""              # one oracle field missing
        t[3][col["oracle_nees"]] = str(float(t[3][col["oracle_nees"]]) * 2)  # a valid-looking value: the row CRC tells
        with open(bad, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows(t)
        shutil.copy(full + ".meta.json", bad + ".meta.json")
        r = run([PY, MERGE, "--out", self.path("m.csv"), bad])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("invalid row", r.stderr)
        self.assertEqual(run([PY, COMPARE, bad, full]).returncode, 2)
        r = sweep(*grid, "--out", bad, "--resume")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stderr.count("sweep: dropping invalid row "), 3, r.stderr)
        self.assertSame(bad, full)
        # Shards of an oracle grid merge into the one-table result.
        parts = []
        for k in (1, 2):
            p = self.path(f"s{k}.csv")
            self.assertEqual(sweep(*grid, "--shard", f"{k}/2", "--out", p).returncode, 0)
            parts.append(p)
        merged = self.path("merged.csv")
        r = run([PY, MERGE, "--out", merged] + parts)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertSame(merged, full)
        # A plain table is another grid for an oracle resume (its set differs), and a plain shard does not merge with oracle ones.
        plain = self.path("plain.csv")
        self.assertEqual(sweep(*self.GRID, "--shard", "2/2", "--out", plain).returncode, 0)
        r = run([PY, MERGE, "--out", self.path("m2.csv"), parts[0], plain])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("differ", r.stderr)

    def test_old_tables_without_the_results_field_still_resume(self):
        # A table and description written before the oracle columns existed: no 'results' in the .meta.json.
        out = self.path("old.csv")
        g = ["--axis", "agents=1..3", "--seeds", "2", "--set", "duration_s=2"]
        self.assertEqual(sweep(*g, "--out", out).returncode, 0)
        with open(out + ".meta.json") as f:
            meta = json.load(f)
        del meta["results"]
        with open(out + ".meta.json", "w") as f:
            json.dump(meta, f)
        with open(out) as f:
            lines = f.readlines()
        with open(out, "w") as f:
            f.writelines(lines[:4])
        r = sweep(*g, "--out", out, "--resume")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("3 of 6 runs done", r.stderr)
        self.assertEqual(len(rows(out)), 7)


if __name__ == "__main__":
    unittest.main()
