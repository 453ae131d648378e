"""scripts/sweep.sh: Monte-Carlo sweeps over any preferences (SPEC 8, docs/sweeps.md).

Expands the grid, takes this shard's slice, skips what the table already holds
(--resume), checks every run's preferences, then hands the remaining runs to
swarmulator-batch, which runs them on J threads and appends one row per run.
Bad input: a message and exit status 2, the results table untouched. A table or
description that cannot be written (disk full, I/O error): exit status 3. Either way
the lock file is removed.
"""
import argparse
import csv
import glob
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sweeplib as sl  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def die(msg, status=2):
    print(f"sweep: {msg}", file=sys.stderr)
    sys.exit(status)


class Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: same prefix, status 2
        self.print_usage(sys.stderr)
        die(message)


def find_batch(explicit):
    """--batch, $SWARMULATOR_BATCH, beside the ./swarmulator symlink's target, or the newest build."""
    for c in (explicit, os.environ.get("SWARMULATOR_BATCH")):
        if c:
            if not os.access(c, os.X_OK):
                die(f"swarmulator-batch not found at '{c}'", 1)
            return c
    link = os.path.join(REPO, "swarmulator")
    if os.path.exists(link):
        c = os.path.join(os.path.dirname(os.path.realpath(link)), "swarmulator-batch")
        if os.access(c, os.X_OK):
            return c
    found = sorted(glob.glob(os.path.join(REPO, "build", "*", "swarmulator-batch")), key=os.path.getmtime)
    if found:
        return found[-1]
    die("swarmulator-batch is not built (run 'make build' at the repository root, or pass --batch PATH)", 1)


def check_out(out):
    """The results table must be a file we can write: found before anything runs (exit 2)."""
    if os.path.isdir(out):
        raise sl.SweepError(f"--out {out}: is a directory (expected a file name, e.g. {os.path.join(out, 'results.csv')})")
    d = os.path.dirname(os.path.abspath(out))
    while not os.path.isdir(d):  # the folder is created later (after validation): its nearest existing parent must be writable
        if os.path.exists(d):
            raise sl.SweepError(f"--out {out}: {d} is not a folder")
        d = os.path.dirname(d)
    if not os.access(d, os.W_OK):
        raise sl.SweepError(f"--out {out}: the folder {d} is not writable (read-only file system or no permission)")
    if os.path.exists(out) and not os.access(out, os.W_OK):
        raise sl.SweepError(f"--out {out}: the table is not writable")


def main(argv):
    ap = Parser(prog="scripts/sweep.sh", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--axis", action="append", default=[], metavar="KEY=VALUES",
                    help="a swept preference: v1,v2,... or a..b (integers) or a:b:n (n evenly spaced); repeatable")
    ap.add_argument("--grid", metavar="FILE", help="grid file with 'axis KEY = VALUES', 'seeds = S', 'set KEY = VALUE' lines")
    ap.add_argument("--seeds", metavar="S", help="seeds 1..S (or a..b, or a list)")
    ap.add_argument("--out", metavar="FILE.csv", help="results table (one row per run)")
    ap.add_argument("--jobs", metavar="J", type=int, help="worker threads (default: $SLURM_CPUS_PER_TASK or the number of cores)")
    ap.add_argument("--resume", action="store_true", help="keep the rows already in --out and run only the missing ones")
    ap.add_argument("--shard", metavar="K/N", help="run only shard K of N (1 <= K <= N): every N-th run of the grid")
    ap.add_argument("--conf", metavar="FILE", default="conf/parameters.xml", help="preferences file (default conf/parameters.xml)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="fixed preference for every run; repeatable")
    ap.add_argument("--print-jobs", action="store_true", help="print the runs this command would do (CSV) and exit")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--batch", metavar="PATH", help="the swarmulator-batch binary (default: beside ./swarmulator)")
    ap.add_argument("--allow-other-build", action="store_true",
                    help="with --resume: accept a table started by another build of swarmulator-batch")
    a = ap.parse_args(argv)

    lock = None
    try:
        axes, seeds, sets = [], None, []
        if a.grid:
            axes, seeds, sets = sl.read_grid_file(a.grid)
        axes += [sl.parse_axis(s) for s in a.axis]
        if a.seeds is not None:
            if seeds is not None:
                raise sl.SweepError("--seeds given on the command line and in the grid file (expected one of them)")
            seeds = sl.parse_seeds(a.seeds)
        if seeds is None:
            raise sl.SweepError("no seeds (expected --seeds S or 'seeds = S' in the grid file)")
        sets += a.set  # no axis: the scenario itself, once per seed
        shard = sl.parse_shard(a.shard) if a.shard is not None else None
        if a.jobs is not None and a.jobs < 1:
            raise sl.SweepError(f"--jobs {a.jobs}: expected at least 1 worker")
        if not a.out and not a.print_jobs:
            raise sl.SweepError("no results table (expected --out FILE.csv)")
        if a.out and not a.print_jobs:
            check_out(a.out)
        if not os.path.isfile(a.conf):
            raise sl.SweepError(f"--conf {a.conf}: no such preferences file")
        batch = find_batch(a.batch)
        keys = subprocess.run([batch, "--list-keys"], check=True, capture_output=True, text=True).stdout.split()
        grid = sl.Grid(axes, seeds, sets, conf=a.conf, conf_sha256=sl.file_sha256(a.conf))
        grid.validate(set(keys))
        all_jobs = grid.jobs()
        mine = sl.shard_jobs(all_jobs, shard)
        meta = grid.meta(shard)
        meta["build"] = sl.file_sha256(batch)  # a resumed table must not mix two simulators

        # Every run of the whole grid must be a valid scenario, so all shards fail alike.
        base_args = ["--conf", a.conf] + [x for s in sets for x in ("--set", s)]
        chk = subprocess.run([batch, "--check", "--list-columns", "--list-inputs", "--jobs", "-", "--name", "grid"] + base_args,
                             input=sl.jobs_csv(grid.columns, all_jobs), capture_output=True, text=True)
        if chk.returncode != 0:
            die(chk.stderr.strip().replace("swarmulator-batch: ", "", 1), 2 if chk.returncode == 2 else 1)
        out_lines = chk.stdout.splitlines()
        # The runner says which result columns it writes (the oracle's when some run has oracle=on,
        # whether from an axis, a --set or the preferences file).
        header = next(csv.reader([out_lines[1]])) if len(out_lines) > 1 else []
        if header[:len(grid.columns)] != grid.columns:
            die(f"{batch} --check printed the header '{out_lines[1] if len(out_lines) > 1 else ''}' "
                f"(expected it to start with {','.join(grid.columns)})", 1)
        grid.results = header[len(grid.columns):]
        meta["results"] = grid.results
        # Every file the runs read (preferences, trajectories) is part of the table's identity:
        # one edited between a kill and a resume would mix two scenarios in one table.
        grid.inputs = {f: sl.file_sha256(f) for f in out_lines[2:] if f}
        meta["inputs"] = grid.inputs

        exists = bool(a.out) and os.path.isfile(a.out) and os.path.getsize(a.out) > 0
        if exists and not a.resume and not a.print_jobs:
            raise sl.SweepError(f"--out {a.out}: the table exists; pass --resume to complete it or choose another file")
        if a.out and not a.print_jobs:
            if os.path.dirname(a.out):
                try:
                    os.makedirs(os.path.dirname(a.out), exist_ok=True)
                except OSError as e:
                    die(f"--out {a.out}: cannot make the folder {os.path.dirname(a.out)} ({e.strerror})", sl.EXIT_WRITE_ERROR)
            lock = sl.TableLock(a.out)  # held from before the table is read until the runner ends

        done, truncate_at, keep = set(), None, None
        if exists and a.resume:
            old = sl.read_meta(a.out)
            if old is not None:
                diff = sl.meta_differences(old, meta)
                if diff:
                    raise sl.SweepError(f"--resume: {a.out} was made by another grid (it differs in: {', '.join(diff)}; "
                                        f"see {a.out}{sl.META_SUFFIX})")
                if old.get("build") not in (None, meta["build"]) and not a.allow_other_build:
                    raise sl.SweepError(f"--resume: {a.out} was started by another build of swarmulator-batch; its rows "
                                        f"would mix two simulators (start a new table, or pass --allow-other-build)")
            header, rows, end = sl.read_table(a.out)
            if header != grid.header:
                raise sl.SweepError(f"--resume: {a.out} was made by another grid (columns {','.join(header or [])}, "
                                    f"expected {','.join(grid.header)})")
            wanted = set(mine)
            ncol = len(grid.columns)
            bad = []
            valid = []
            for i, r in enumerate(rows, 2):
                key = tuple(r[:ncol])
                problem = sl.row_problem(grid.header, r)
                if problem:
                    bad.append(f"{a.out}:{i}: {problem}")
                    continue
                if key not in wanted:
                    raise sl.SweepError(f"--resume: {a.out}:{i}: run ({', '.join(f'{c}={v}' for c, v in zip(grid.columns, key))}) "
                                        f"is not in this grid{' shard' if shard else ''}: the table was made by another grid")
                if key in done:
                    raise sl.SweepError(f"--resume: {a.out}:{i}: run ({', '.join(f'{c}={v}' for c, v in zip(grid.columns, key))}) "
                                        f"appears twice (expected each run once; was the table written by two sweeps?)")
                done.add(key)
                valid.append(r)
            if bad:
                keep = valid  # rewritten without the rows that cannot be trusted; those runs are done again
                for b in bad[:5]:
                    print(f"sweep: dropping invalid row {b}", file=sys.stderr)
                if len(bad) > 5:
                    print(f"sweep: ... and {len(bad) - 5} more invalid rows", file=sys.stderr)
            elif end < os.path.getsize(a.out):
                truncate_at = end
        todo = [j for j in mine if j not in done]
        if a.print_jobs:
            sys.stdout.write(sl.jobs_csv(grid.columns, todo))
            return 0
    except sl.SweepError as e:
        if lock:
            lock.release()
        die(str(e))
    except subprocess.CalledProcessError as e:
        if lock:
            lock.release()
        die(f"{e.cmd[0]} failed: {e.stderr.strip()}", 1)
    except OSError as e:  # reading an input (the table, an input file to hash)
        if lock:
            lock.release()
        die(f"{e.filename or a.out}: {e.strerror}")

    # From here on the input is valid: repair a torn last row, describe the grid, run.
    try:
        if keep is not None:
            sl.write_text_atomic(a.out, sl.table_csv(grid.header, keep))
            print(f"sweep: {len(todo)} runs to do after dropping invalid rows", file=sys.stderr)
        if truncate_at is not None:
            with open(a.out, "r+b") as f:
                f.truncate(truncate_at)
            print(f"sweep: dropped a partial last row of {a.out}", file=sys.stderr)
        if sl.read_meta(a.out) is None or sl.meta_differences(sl.read_meta(a.out), meta):
            sl.write_meta(a.out, meta)
        if not todo:
            if not os.path.exists(a.out) or os.path.getsize(a.out) == 0:
                sl.write_text_atomic(a.out, sl.table_csv(grid.header, []))
            print(f"sweep: all {len(mine)} runs already in {a.out}", file=sys.stderr)
            lock.release()
            return 0
    except sl.SweepWriteError as e:
        lock.release()
        die(str(e), sl.EXIT_WRITE_ERROR)
    except sl.SweepError as e:
        lock.release()
        die(str(e))
    except OSError as e:
        lock.release()
        die(f"--out {a.out}: cannot write ({e.strerror})", sl.EXIT_WRITE_ERROR)
    if done:
        print(f"sweep: resuming {a.out}: {len(done)} of {len(mine)} runs done", file=sys.stderr)
    threads = a.jobs or int(os.environ.get("SLURM_CPUS_PER_TASK", 0) or 0) or os.cpu_count() or 1
    args = [batch, "--jobs", "-", "--out", a.out, "--threads", str(threads), "--done-before", str(len(done)),
            "--progress", "off" if a.quiet else "on"] + base_args
    # The job list goes in on an unlinked temporary file and the runner replaces
    # this process: a signal to sweep.sh reaches the runner, nothing is left behind.
    tmp = tempfile.TemporaryFile()
    tmp.write(sl.jobs_csv(grid.columns, todo).encode())
    tmp.flush()
    tmp.seek(0)
    os.dup2(tmp.fileno(), 0)
    args += lock.keep_across_exec()  # the runner removes the lock file when it ends
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(batch, args)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
