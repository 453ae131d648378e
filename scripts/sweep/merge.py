"""Merge shard tables of one grid into one sorted results table (docs/sweeps.md).

  merge.py --out MERGED.csv SHARD.csv [SHARD.csv ...] [--partial] [--force]

Checks that the shards come from the same grid (their .meta.json), that every
row is valid (result fields, status, row_crc), that no run appears twice and,
unless --partial, that every run of the grid is there. Writes MERGED.csv (grid order) and its .meta.json atomically.
An existing MERGED.csv is refused (exit 2) unless --force.
Bad input: a message and exit status 2, nothing written. A file that cannot be
written (disk full, I/O error): exit status 3, the older MERGED.csv as it was.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sweeplib as sl  # noqa: E402


def merge(out, shards, partial=False, force=False):
    if os.path.isdir(out):
        raise sl.SweepError(f"--out {out}: is a directory (expected a file name)")
    if os.path.exists(out) and not force:
        raise sl.SweepError(f"--out {out}: the table exists (expected a new file name, or --force to replace it)")
    header, grid, meta0, rows = None, None, None, {}
    for path in shards:
        if not os.path.exists(path):
            raise sl.SweepError(f"{path}: no such shard table")
        h, rs, _ = sl.read_table(path)
        if h is None:
            continue  # a shard with nothing to do writes only its description
        if header is None:
            header = h
        elif h != header:
            raise sl.SweepError(f"{path}: columns {','.join(h)} differ from {shards[0]}'s {','.join(header)}")
        m = sl.read_meta(path)
        if m is not None:
            if meta0 is None:
                meta0 = m
            else:
                diff = [d for d in sl.meta_differences(meta0, m) if d != "shard"]
                if diff:
                    raise sl.SweepError(f"{path}: made by another grid than the other shards (differs in: {', '.join(diff)})")
                if m.get("build") != meta0.get("build"):
                    print(f"merge: warning: {path} was made by another build of swarmulator-batch than {shards[0]}",
                          file=sys.stderr)
        try:
            ncol, _ = sl.split_header(header)  # with or without the oracle columns
        except sl.SweepError as e:
            raise sl.SweepError(f"{path}: {e}")
        for i, r in enumerate(rs, 2):
            problem = sl.row_problem(header, r)
            if problem:  # merge cannot rerun a run: resume the shard (scripts/sweep.sh --resume drops and reruns it)
                raise sl.SweepError(f"{path}:{i}: invalid row: {problem} (resume that shard with scripts/sweep.sh --resume)")
            key = tuple(r[:ncol])
            if key in rows:
                raise sl.SweepError(f"{path}:{i}: run {key} appears twice (also in {rows[key][1]}; expected each run in one shard once)")
            rows[key] = (r, f"{path}:{i}")
    if header is None:
        raise sl.SweepError("no rows in any shard")
    ncol, _ = sl.split_header(header)
    if meta0 is not None:
        grid = sl.Grid.from_meta(meta0)
        if grid.header != header:
            raise sl.SweepError(f"the shards' columns do not match their grid description ({','.join(grid.header)})")
        expected = set(grid.jobs())
        extra = [k for k in rows if k not in expected]
        if extra:
            raise sl.SweepError(f"run {extra[0]} is not in the grid of {shards[0]}{sl.META_SUFFIX}")
        missing = len(expected) - len(rows)
        if missing and not partial:
            raise sl.SweepError(f"{missing} of {len(expected)} runs of the grid are missing (run the missing shards, "
                                f"or resume them, or pass --partial)")
    merged = sl.sort_rows([r for r, _ in rows.values()], ncol, grid)
    sl.write_text_atomic(out, sl.table_csv(header, merged))
    if meta0 is not None:
        m = dict(meta0)
        m["shard"] = None
        sl.write_meta(out, m)
    return len(merged)


def main(argv):
    ap = argparse.ArgumentParser(prog="merge.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--partial", action="store_true", help="allow missing runs")
    ap.add_argument("--force", action="store_true", help="replace an existing --out table")
    ap.add_argument("shards", nargs="+")
    a = ap.parse_args(argv)
    try:
        n = merge(a.out, a.shards, a.partial, a.force)
    except sl.SweepError as e:
        print(f"merge: {e}", file=sys.stderr)
        return sl.EXIT_BAD_INPUT
    except sl.SweepWriteError as e:
        print(f"merge: {e}", file=sys.stderr)
        return sl.EXIT_WRITE_ERROR
    print(f"merge: {n} runs from {len(a.shards)} table(s) -> {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
