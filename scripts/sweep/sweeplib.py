"""Grids, shards and results tables of scripts/sweep.sh (docs/sweeps.md).

Standard library only. Every user mistake raises SweepError, which the command
line tools turn into a message and exit status 2 before anything is written; a
file that cannot be written (disk full, I/O error) raises SweepWriteError, exit
status 3.
"""
import csv
import difflib
import errno
import fcntl
import hashlib
import io
import itertools
import json
import math
import os
import re
import tempfile
import zlib

# status: ok, or diverged (a run whose state stopped being finite: no result fields);
# row_crc: CRC-32 of the row's other fields joined by U+001F, so a corrupted row is found.
RESULT_COLUMNS = ["rmse_m", "nees", "rejected_updates", "wall_s", "trace_hash", "status", "row_crc"]
# A table in which some run has oracle=on (SPEC 5.1) carries the centralised filter beside the run and the
# PCRB after rejected_updates (empty for a run with oracle=off); a table without the oracle keeps the old layout.
ORACLE_COLUMNS = ["oracle_rmse_m", "oracle_nees", "oracle_rejected", "bound_m", "rmse_over_bound"]
RESULT_COLUMNS_ORACLE = RESULT_COLUMNS[:3] + ORACLE_COLUMNS + RESULT_COLUMNS[3:]
RESULT_LAYOUTS = (RESULT_COLUMNS_ORACLE, RESULT_COLUMNS)
# Columns that may differ between two runs of the same job (compare.py, merge.py ignore them).
VOLATILE_COLUMNS = ("wall_s", "row_crc")
STATUSES = ("ok", "diverged")
META_SUFFIX = ".meta.json"
LOCK_SUFFIX = ".lock"
META_VERSION = 2


class SweepError(Exception):
    """Bad input: reported as 'sweep: <message>' with exit status 2."""


class SweepWriteError(Exception):
    """An output that could not be written (disk full, I/O error): exit status 3."""


EXIT_BAD_INPUT = 2
EXIT_WRITE_ERROR = 3
# The longest field a table may hold (Python's csv default limit): a longer one is no results row.
MAX_FIELD_CHARS = 131072


_INT = r"[+-]?\d+"
_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_RANGE_RE = re.compile(rf"^({_INT})\.\.({_INT})$")
_SPACED_RE = re.compile(rf"^({_NUM}):({_NUM}):({_INT})$")


def format_number(x):
    """Text of a generated value: integers without a point, others to 12 digits."""
    if abs(x - round(x)) < 1e-9 * max(1.0, abs(x)):
        return str(int(round(x)))
    return "%.12g" % x


def expand_item(item, where):
    """One comma-separated item: 'a..b' (integers), 'a:b:n' (n evenly spaced) or a literal."""
    m = _RANGE_RE.match(item)
    if m:
        a, b = int(m.group(1)), int(m.group(2))
        if a > b:
            raise SweepError(f"{where}: '{item}': range start {a} is greater than its end {b} (expected a..b with a <= b)")
        return [str(v) for v in range(a, b + 1)]
    m = _SPACED_RE.match(item)
    if m:
        a, b, n = float(m.group(1)), float(m.group(2)), int(m.group(3))
        if n < 1:
            raise SweepError(f"{where}: '{item}': {n} values requested (expected a:b:n with n >= 1)")
        if n == 1:
            return [format_number(a)]
        return [format_number(a + (b - a) * k / (n - 1)) for k in range(n)]
    if ".." in item:
        raise SweepError(f"{where}: '{item}' is not an integer range (expected a..b with integers a <= b)")
    if item.count(":") == 2 and re.match(r"^[^:]*:[^:]*:[^:]*$", item):
        raise SweepError(f"{where}: '{item}' is not an evenly spaced axis (expected a:b:n, numbers a, b and an integer n >= 1)")
    return [item]


def parse_values(text, where):
    """'v1,v2,...' where each item may be 'a..b' or 'a:b:n'. Raises SweepError."""
    text = text.strip()
    if not text:
        raise SweepError(f"{where}: no values (expected v1,v2,..., a..b or a:b:n)")
    values = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise SweepError(f"{where}: empty value in '{text}' (expected v1,v2,... without empty items)")
        values.extend(expand_item(item, where))
    seen = set()
    for v in values:
        if v in seen:
            raise SweepError(f"{where}: value '{v}' appears twice (expected each value once)")
        seen.add(v)
    return values


def parse_axis(spec, where="--axis"):
    """'key=values' -> (key, [values])."""
    if "=" not in spec:
        raise SweepError(f"{where} '{spec}': not an axis (expected key=v1,v2,..., key=a..b or key=a:b:n)")
    key, text = spec.split("=", 1)
    key = key.strip()
    if not key:
        raise SweepError(f"{where} '{spec}': no preference key before '=' (expected key=values)")
    return key, parse_values(text, f"{where} {key}")


def parse_seeds(text, where="--seeds"):
    """'S' -> seeds 1..S; or an explicit list/range such as '5..9' or '1,4,7'."""
    text = text.strip()
    if re.fullmatch(r"\d+", text):
        s = int(text)
        if s < 1:
            raise SweepError(f"{where} {text}: no seeds (expected a count >= 1, a range a..b or a list)")
        return [str(v) for v in range(1, s + 1)]
    values = parse_values(text, where)
    for v in values:
        if not re.fullmatch(r"\d+", v):
            raise SweepError(f"{where}: seed '{v}' is not a non-negative integer")
    return [str(int(v)) for v in values]


def parse_shard(text):
    """'K/N' with 1 <= K <= N -> (K, N)."""
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", text or "")
    if not m:
        raise SweepError(f"--shard '{text}': not a shard (expected K/N, e.g. 2/8, with 1 <= K <= N)")
    k, n = int(m.group(1)), int(m.group(2))
    if n < 1 or k < 1 or k > n:
        raise SweepError(f"--shard {text}: shard {k} of {n} does not exist (expected K/N with 1 <= K <= N)")
    return k, n


def read_grid_file(path):
    """A grid file: '#' comments and lines of
         axis KEY = VALUES      (same forms as --axis)
         seeds = S              (same forms as --seeds)
         set KEY = VALUE        (same as --set)
    Returns (axes [(key, values)], seeds or None, sets [str])."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise SweepError(f"--grid {path}: cannot read the grid file ({e.strerror})")
    axes, seeds, sets = [], None, []
    for no, raw in enumerate(lines, 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"{path}:{no}"
        m = re.fullmatch(r"(axis|set)\s+([^=\s]+)\s*=\s*(.*)", line)
        if m and m.group(1) == "axis":
            axes.append(parse_axis(f"{m.group(2)}={m.group(3)}", where=f"{where}: axis"))
            continue
        if m and m.group(1) == "set":
            if not m.group(3).strip():
                raise SweepError(f"{where}: 'set {m.group(2)}' has no value (expected set KEY = VALUE)")
            sets.append(f"{m.group(2)}={m.group(3).strip()}")
            continue
        m = re.fullmatch(r"seeds\s*=\s*(.*)", line)
        if m:
            if seeds is not None:
                raise SweepError(f"{where}: seeds given twice (expected one 'seeds = S' line)")
            seeds = parse_seeds(m.group(1), where=f"{where}: seeds")
            continue
        raise SweepError(f"{where}: '{line}' is not a grid line (expected 'axis KEY = VALUES', 'seeds = S' or 'set KEY = VALUE')")
    return axes, seeds, sets


class Grid:
    """Axes x seeds, expanded in a fixed order: the first axis varies slowest, the seed fastest."""

    def __init__(self, axes, seeds, sets=(), conf=None, conf_sha256=None, inputs=None, results=None):
        self.axes = [(k, list(v)) for k, v in axes]
        self.seeds = list(seeds)
        self.sets = list(sets)
        self.conf = conf
        self.conf_sha256 = conf_sha256
        self.inputs = inputs  # {path: sha256} of every file the runs read (preferences, trajectories)
        # The result columns swarmulator-batch writes for this grid (with the oracle's when a run has oracle=on).
        self.results = list(results) if results is not None else list(RESULT_COLUMNS)

    def validate(self, known_keys):
        seen = set()
        if not self.seeds:
            raise SweepError("no seeds (expected --seeds S or 'seeds = S' in the grid file)")
        for key, values in self.axes:
            if key == "seed":
                raise SweepError("--axis seed: the seed is not an axis (expected --seeds S, a..b or a list)")
            if key not in known_keys:
                close = difflib.get_close_matches(key, sorted(known_keys), n=1)
                hint = f" such as '{close[0]}'" if close else ""
                raise SweepError(f"--axis {key}: unknown preference (expected a known preference{hint}; see ./swarmulator --list-params)")
            if key in seen:
                raise SweepError(f"--axis {key}: axis given twice (expected each key once)")
            seen.add(key)
            if not values:
                raise SweepError(f"--axis {key}: no values")
        for s in self.sets:
            key = s.split("=", 1)[0].strip()
            if "=" not in s or not key:
                raise SweepError(f"--set '{s}': not an assignment (expected key=value)")
            if key not in known_keys:
                raise SweepError(f"--set {key}: unknown preference (see ./swarmulator --list-params)")
            if key in seen:
                raise SweepError(f"--set {key}: '{key}' is also an axis (expected a key either swept or set)")

    @property
    def columns(self):
        return [k for k, _ in self.axes] + ["seed"]

    @property
    def header(self):
        return self.columns + self.results

    def jobs(self):
        """Every run of the grid, as tuples of value text in column order."""
        return [tuple(c) for c in itertools.product(*[v for _, v in self.axes], self.seeds)]

    def meta(self, shard=None):
        return {
            "version": META_VERSION,
            "axes": [[k, v] for k, v in self.axes],
            "seeds": self.seeds,
            "set": self.sets,
            "conf": self.conf,
            "conf_sha256": self.conf_sha256,
            "inputs": self.inputs,
            "results": self.results,
            "shard": None if shard is None else f"{shard[0]}/{shard[1]}",
        }

    @staticmethod
    def from_meta(m):
        # A description written before the oracle columns existed has no 'results': the old layout.
        return Grid([(k, v) for k, v in m["axes"]], m["seeds"], m.get("set", []), m.get("conf"), m.get("conf_sha256"),
                    m.get("inputs"), m.get("results"))


def shard_jobs(jobs, shard):
    """Shard K/N takes every N-th run starting at the (K-1)-th: disjoint, covering, balanced."""
    if shard is None:
        return list(jobs)
    k, n = shard
    return [j for i, j in enumerate(jobs) if i % n == k - 1]


def file_sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 16), b""):
            h.update(block)
    return h.hexdigest()


def jobs_csv(columns, jobs):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    w.writerows(jobs)
    return buf.getvalue()


def read_table(path):
    """-> (header, rows, complete_bytes): rows as lists of text; a last line without
    its line break (a run killed while writing) is left out and complete_bytes
    tells where the complete lines end. A table that is not UTF-8 text or not CSV
    (an unterminated quote, a field over MAX_FIELD_CHARS) raises SweepError naming the line."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise SweepError(f"{path}: cannot read the table ({e.strerror})")
    end = data.rfind(b"\n") + 1
    try:
        text = data[:end].decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise SweepError(f"{path}:{line}: byte 0x{data[e.start]:02x} at column {col} is not UTF-8 text "
                         f"(expected a results table written by swarmulator-batch)")
    reader = csv.reader(io.StringIO(text))
    rows = []
    try:
        for r in reader:
            if any(len(v) > MAX_FIELD_CHARS for v in r):
                raise csv.Error(f"field larger than field limit ({MAX_FIELD_CHARS})")
            rows.append(r)
    except csv.Error as e:
        raise SweepError(f"{path}:{reader.line_num}: not a CSV row ({e}; expected fields of at most "
                         f"{MAX_FIELD_CHARS:,} characters, quotes closed)")
    rows = [r for r in rows if r]
    if not rows:
        return None, [], end
    return rows[0], rows[1:], end


def write_text_atomic(path, text):
    """`path` replaced by `text` at once, or left as it was: written under a new unique
    name in the same folder (mkstemp: never an existing file, so two writers or a file
    called PATH.tmp are never overwritten), synced, renamed. Killed before the rename, the
    temporary `PATH.tmp.<random>` is left and harmless (the next write makes another)."""
    d = os.path.dirname(os.path.abspath(path))
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".tmp.", dir=d)
        os.fchmod(fd, 0o666 & ~_umask())
        with open(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        if tmp:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        raise SweepWriteError(f"{path}: cannot write ({e.strerror})")


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


def _meta_problem(m):
    """Why a parsed grid description is not one (None if it is): its shape, key by key."""
    if not isinstance(m, dict):
        return f"a JSON {type(m).__name__}, not an object"

    def strings(v):
        return isinstance(v, list) and all(isinstance(x, str) for x in v)

    if "axes" not in m or "seeds" not in m:
        return "no 'axes' or no 'seeds'"
    axes = m["axes"]
    if not (isinstance(axes, list) and all(isinstance(a, list) and len(a) == 2 and isinstance(a[0], str) and strings(a[1])
                                           for a in axes)):
        return f"'axes' is {json.dumps(axes)[:60]} (expected a list of [key, [values...]] pairs)"
    if not strings(m["seeds"]):
        return f"'seeds' is {json.dumps(m['seeds'])[:60]} (expected a list of seed texts)"
    for k in ("set", "results"):
        if m.get(k) is not None and not strings(m[k]):
            return f"'{k}' is {json.dumps(m[k])[:60]} (expected a list of texts)"
    inputs = m.get("inputs")
    if inputs is not None and not (isinstance(inputs, dict) and all(isinstance(v, str) for v in inputs.values())):
        return f"'inputs' is {json.dumps(inputs)[:60]} (expected an object of path: sha256)"
    for k in ("conf", "conf_sha256", "shard", "build"):
        if m.get(k) is not None and not isinstance(m[k], str):
            return f"'{k}' is {json.dumps(m[k])[:60]} (expected a text or null)"
    if "version" in m and not isinstance(m["version"], int):
        return f"'version' is {json.dumps(m['version'])[:60]} (expected an integer)"
    return None


def read_meta(table_path):
    p = table_path + META_SUFFIX
    if not os.path.exists(p):
        return None
    try:
        with open(p, encoding="utf-8") as f:
            m = json.load(f)
    except (OSError, ValueError) as e:
        raise SweepError(f"{p}: unreadable grid description ({e})")
    problem = _meta_problem(m)
    if problem:
        raise SweepError(f"{p}: not a grid description: {problem}")
    return m


def write_meta(table_path, meta):
    write_text_atomic(table_path + META_SUFFIX, json.dumps(meta, indent=1) + "\n")


def meta_differences(a, b, ignore=("conf", "build")):
    """Names of the grid fields in which two grid descriptions differ; an input file
    whose content changed is named ('input trajectories/x.txt')."""
    keys = ["version", "axes", "seeds", "set", "conf_sha256", "shard", "conf", "build"]
    out = [k for k in keys if k not in ignore and a.get(k) != b.get(k)]
    if a.get("results", RESULT_COLUMNS) != b.get("results", RESULT_COLUMNS):  # absent = the old layout
        out.append("results")
    ia, ib = a.get("inputs") or {}, b.get("inputs") or {}
    out += [f"input {p}" for p in sorted(set(ia) | set(ib)) if ia.get(p) != ib.get(p)]
    return out


def row_crc(fields):
    """CRC-32 (zlib's, IEEE 802.3) of the fields joined by U+001F, as 8 hex digits (src/batch/csv.cpp)."""
    return "%08x" % (zlib.crc32("\x1f".join(fields).encode("utf-8")) & 0xFFFFFFFF)


def _number(text, integer=False):
    try:
        v = int(text) if integer else float(text)
    except ValueError:
        return None
    return v if (integer or math.isfinite(v)) and v >= 0 else None


def split_header(header):
    """-> (number of job columns, result columns) of a results table's header, whichever of the two
    layouts (with or without the oracle columns) it has. Raises SweepError for any other header."""
    for layout in RESULT_LAYOUTS:
        n = len(header) - len(layout)
        if n >= 0 and list(header[n:]) == layout:
            return n, layout
    raise SweepError(f"result columns {','.join(header[-len(RESULT_COLUMNS):])} (expected the table to end in "
                     f"{','.join(RESULT_COLUMNS)} or {','.join(RESULT_COLUMNS_ORACLE)}; "
                     f"a table of an older swarmulator-batch: run its grid again)")


def row_problem(header, row):
    """Why a results row cannot be trusted (None if it can): field count, each result
    field's form (finite numbers, 16 hex digits, a known status), the oracle fields
    (all present or all empty; present exactly when the run's own oracle column says on)
    and the row's CRC."""
    if len(row) != len(header):
        return f"{len(row)} fields (expected {len(header)})"
    f = dict(zip(header, row))
    if f["status"] not in STATUSES:
        return f"status '{f['status']}' (expected one of {', '.join(STATUSES)})"
    oracle = [k for k in ORACLE_COLUMNS if k in f]
    if f["status"] == "ok":
        for k, integer in (("rmse_m", False), ("nees", False), ("rejected_updates", True)):
            if _number(f[k], integer) is None:
                return f"{k} '{f[k]}' is not a finite number >= 0"
        have = [k for k in oracle if f[k] != ""]
        if have and len(have) != len(oracle):
            return f"oracle fields {', '.join(k for k in oracle if f[k] == '')} empty, others not (expected all or none)"
        if "oracle" in f and have and f["oracle"] != "on":
            return f"oracle fields in a run with oracle={f['oracle']}"
        if "oracle" in f and not have and f["oracle"] == "on" and oracle:
            return "a run with oracle=on without its oracle fields"
        for k in have:
            if _number(f[k], k == "oracle_rejected") is None:
                return f"{k} '{f[k]}' is not a finite number >= 0"
    elif any(f[k] for k in ["rmse_m", "nees", "rejected_updates"] + oracle):
        return "a diverged run with result values"
    if _number(f["wall_s"]) is None:
        return f"wall_s '{f['wall_s']}' is not a finite number >= 0"
    if not re.fullmatch(r"[0-9a-f]{16}", f["trace_hash"]):
        return f"trace_hash '{f['trace_hash']}' is not 16 hex digits"
    if f["row_crc"] != row_crc(row[:-1]):
        return "row_crc does not match the row (corrupted)"
    return None


class TableLock:
    """An exclusive lock on a results table (flock on TABLE.lock), held by this process and
    by the runner it becomes (the descriptor survives exec; swarmulator-batch --lock-fd/--lock-file
    removes the file when it ends). Whoever holds the lock removes the file before releasing it, so
    a lock taken on a file that was removed meanwhile is no lock: it is taken again on the new file."""

    def __init__(self, table_path):
        self.path = table_path + LOCK_SUFFIX
        for _ in range(100):
            try:
                self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as e:
                raise SweepError(f"--out {table_path}: cannot create the lock file {self.path} ({e.strerror})")
            try:
                fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                os.close(self.fd)
                if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                    raise SweepError(f"--out {table_path}: cannot lock {self.path} ({e.strerror})")
                raise SweepError(f"--out {table_path}: another sweep is writing this table (it holds {self.path}); "
                                 f"expected one sweep per table: wait for it to end or choose another --out")
            try:
                st, mine = os.stat(self.path), os.fstat(self.fd)
                if (st.st_dev, st.st_ino) == (mine.st_dev, mine.st_ino):
                    return
            except FileNotFoundError:
                pass
            os.close(self.fd)  # the previous holder removed it between our open and our lock
        raise SweepError(f"--out {table_path}: cannot lock {self.path} (it keeps being removed)")

    def keep_across_exec(self):
        os.set_inheritable(self.fd, True)
        return ["--lock-fd", str(self.fd), "--lock-file", self.path]

    def release(self):
        """The sweep ends here (bad input, a write error, nothing to run): remove the file, then unlock."""
        try:
            os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)

    abandon = release


def natural_key(row, ncols):
    """Sort key for the first ncols fields: numbers numerically, then text."""
    out = []
    for v in row[:ncols]:
        try:
            out.append((0, float(v), ""))
        except ValueError:
            out.append((1, 0.0, v))
    return out


def sort_rows(rows, ncols, grid=None):
    """Grid order when the grid is known (first axis slowest, seed fastest), else natural order."""
    if grid is not None:
        index = {j: i for i, j in enumerate(grid.jobs())}
        return sorted(rows, key=lambda r: (index.get(tuple(r[:ncols]), len(index)), natural_key(r, ncols)))
    return sorted(rows, key=lambda r: natural_key(r, ncols))


def table_csv(header, rows):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()
