#!/usr/bin/env python3
"""Worst-case stack of our tasks and interrupt handlers in the cf2 image.

    firmware/tools/stack_usage.py BUILD_DIR [--work DIR] [--min-margin 25] [--verbose]

BUILD_DIR is the out-of-tree build of `make firmware-image` (build/firmware-image: cf/ the fixture,
app/ our tree with its objects and upstream's Kbuild .cmd files). Every translation unit on a path
from an entry point is compiled again with exactly the command line upstream's Kbuild recorded for it
(upstream's flags, -Os -Werror, our patch applied) plus `-fstack-usage -fcallgraph-info=su`, into
--work (objects of the image are not touched). Starting from our translation units, the units that
define a callee are found by symbol (the image's own objects) and compiled in turn, until every callee
on a path is either compiled or a library routine (newlib, libgcc) whose frame is read from the
linked image's disassembly.

Entry points, found in our sources (never listed by hand, so a new task cannot be missed):
  * tasks: every xTaskCreate / xTaskCreateStatic / STATIC_MEM_TASK_CREATE; the stack is the depth
    expression given at creation (evaluated by the compiler with the unit's flags), in StackType_t
    words; the worst path adds CONTEXT_BYTES, the frame FreeRTOS's ARM_CM4F port leaves on a task's
    stack when it is switched out or interrupted;
  * interrupt handlers: every EXTIn_Callback / *_IRQHandler we define; the entry is upstream's IRQ
    handler that calls it (exti.c), on the main stack (MSP), whose size is what the linker leaves
    between the end of .bss and _estack; the line adds EXCEPTION_FRAME_BYTES for a nested entry.
Indirect calls (function pointers) are bounded by INDIRECT_TARGETS below, one entry per calling
function; an indirect call in a function not in the table, an address-taken function of ours that no
entry lists, recursion, or a dynamic frame is an error (exit 1), as is any margin below --min-margin.
Prints one line per entry point: name, worst path (bytes), stack (bytes), margin %, then the path.
"""
import argparse
import concurrent.futures
import os
import re
import shlex
import subprocess
import sys

# FreeRTOS ARM_CM4F port (vendor/FreeRTOS/portable/GCC/ARM_CM4F/port.c, xPortPendSVHandler): an
# interrupted or switched-out task keeps on its own stack the hardware exception frame with the
# lazy FP state (26 words: r0-r3, r12, lr, pc, xPSR, s0-s15, FPSCR, reserved), up to 1 word of
# alignment padding, then `vstmdbeq r0!, {s16-s31}` (16 words) and `stmdb r0!, {r4-r11, r14}`
# (9 words): 52 words.
CONTEXT_BYTES = (26 + 1 + 16 + 9) * 4
# A nested interrupt stacks its hardware frame (with FP state) on the main stack.
EXCEPTION_FRAME_BYTES = (26 + 1) * 4

# Every indirect call on a path from an entry point, keyed by its call site as "file.c:member": the
# file holding the call and the pointer called (the last name before the call's parenthesis, e.g.
# `t->ops->get_estimate(...)` in uwb_peer_twr.c is "uwb_peer_twr.c:get_estimate"; inlining moves a
# call between functions, never between files). Targets are function names, static ones as
# "file.c:name". A site not in the table is an error.
INDIRECT_TARGETS = {
    # libdw1000 (vendor/libdw1000/src/libdw1000.c): dwHandleInterrupt calls the handlers attached to
    # the device it is given; on deck B's paths that is dwmB, whose handlers uwb_peer_twr_init_pw
    # attaches (deck A's device and handlers run in upstream's LPS task, not here). Error and
    # timestamp-available handlers are never attached for dwmB: libdw1000 checks them for NULL.
    "libdw1000.c:handleSent": ["uwb_peer_twr.c:handle_sent"],
    "libdw1000.c:handleReceived": ["uwb_peer_twr.c:handle_received"],
    "libdw1000.c:handleReceiveTimeout": ["uwb_peer_twr.c:handle_rx_timeout"],
    "libdw1000.c:handleReceiveFailed": ["uwb_peer_twr.c:handle_rx_failed"],
    "libdw1000.c:handleError": [], "libdw1000.c:handleReceiveTimestampAvailable": [],
    # libdw1000's SPI / timing layer calls the dwOps_t of the device: deck B's dwOpsB (uwb_deck_b.c).
    "libdw1000.c:spiSetSpeed": ["uwb_deck_b.c:spiSetSpeed"],
    "libdw1000.c:delayms": ["uwb_deck_b.c:delayms"],
    "libdw1000.c:reset": ["uwb_deck_b.c:resetChip"],
    "libdw1000Spi.c:spiRead": ["uwb_deck_b.c:spiRead"],
    "libdw1000Spi.c:spiWrite": ["uwb_deck_b.c:spiWrite"],
    # The engine's estimator hooks (uwb_peer_twr_ops_t; deck B's twrOpsB in uwb_deck_b.c).
    "uwb_peer_twr.c:get_estimate": ["uwb_deck_b.c:getEstimate"],
    "uwb_peer_twr.c:enqueue_distance": ["uwb_deck_b.c:enqueueDistance"],
    "uwb_peer_twr.c:enqueue_distance_scaled": ["uwb_deck_b.c:enqueueDistanceScaled"],
    "uwb_peer_twr.c:enqueue_pairwise": ["uwb_deck_b.c:enqueuePairwise"],
    # ... called from the drone's side of the pairwise scheme (uwb_pw_link.c), with the engine's ops.
    "uwb_pw_link.c:get_estimate": ["uwb_deck_b.c:getEstimate"],
    "uwb_pw_link.c:enqueue_distance": ["uwb_deck_b.c:enqueueDistance"],
    "uwb_pw_link.c:enqueue_pairwise": ["uwb_deck_b.c:enqueuePairwise"],
    "uwb_pw_link.c:get_kalman": ["uwb_deck_b.c:getKalman"],
    "uwb_pw_link.c:enqueue_state_scalar": ["uwb_deck_b.c:enqueueStateScalar"],
    # The scheme's one operation on every own matrix (uwb_pairwise.c: row_op_fn).
    "uwb_pairwise.c:op": ["uwb_pairwise.c:op_cvb", "uwb_pairwise.c:op_left", "uwb_pairwise.c:op_rank1",
                          "uwb_pairwise.c:op_condition"],
    # upstream's console: DEBUG_PRINT -> consolePrintf -> evprintf(consolePutchar, ...).
    "eprintf.c:putcf": ["consolePutchar"],
    # estimatorEnqueue > eventTrigger: the only registration in the image is usddeck.c's (the micro-SD
    # deck cannot be stacked with deck B, IO4; counted anyway: it is linked).
    "eventtrigger.c:callbacks": ["usddeck.c:usddeckEventtriggerCallback"],
    # upstream's persistent storage (storage.c), which deck B calls for its frame-counter reservation
    # (issue 24): the key-value store's memory backend is the EEPROM's, the only one storage.c sets.
    "kve_storage.c:write": ["storage.c:writeEeprom"],
    "kve_storage.c:read": ["storage.c:readEeprom"],
    "kve_storage.c:flush": ["storage.c:flushEeprom"],
    "kve.c:write": ["storage.c:writeEeprom"],
    "kve.c:read": ["storage.c:readEeprom"],
    "kve.c:flush": ["storage.c:flushEeprom"],
    # upstream's fatal path (assertFail > motorsStop): motors_def.c's MotorPerifDef tables.
    "motors.c:setCompare": ["TIM_SetCompare1", "TIM_SetCompare2", "TIM_SetCompare3", "TIM_SetCompare4"],
}
# Our functions whose address is taken but that no indirect call above reaches: entry points and
# upstream's deck-driver / parameter callbacks (called by upstream's system task at init).
ADDRESS_TAKEN_NOT_CALLED_INDIRECTLY = {
    "uwb_deck_b.c:deckBTask",  # task entry (a task line of its own)
    "uwb_deck_b.c:deckBInit", "uwb_deck_b.c:deckBTest", "uwb_deck_b.c:deckBStatus",  # DeckDriver, system task
}

# Upstream's fatal path: a failed ASSERT / configASSERT calls assertFail (cfassert.c), which disables
# interrupts, stops the motors, shows the fault LEDs and resets the MCU. Its own callees assert too
# (ledSet, FreeRTOS's queue code), which closes cycles through it. Counted: the first assertFail with
# everything it calls; not followed: a second assertFail reached from inside the first (a failure
# while the drone is already resetting).
FATAL = "assertFail"

TOOLS = {"nm": "arm-none-eabi-nm", "objdump": "arm-none-eabi-objdump", "gcc": "arm-none-eabi-gcc"}


class Error(Exception):
    pass


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise Error("%s failed:\n%s" % (" ".join(cmd[:3]) if isinstance(cmd, list) else cmd, r.stderr[-2000:]))
    return r.stdout


def short(title):
    """'.../src/twr/uwb_peer_twr.c:name.constprop.0' -> ('uwb_peer_twr.c:name', 'name')."""
    if ":" in title:
        path, name = title.rsplit(":", 1)
        base = re.sub(r"\.(constprop|isra|part|cold)(\.\d+)?", "", name)
        return "%s:%s" % (os.path.basename(path), base), base
    base = re.sub(r"\.(constprop|isra|part|cold)(\.\d+)?", "", title)
    return base, base


class Graph:
    def __init__(self):
        self.frame = {}     # title -> bytes
        self.kind = {}      # title -> static / dynamic / dynamic,bounded
        self.calls = {}     # title -> [callee titles]
        self.indirect = {}  # title -> [site labels]
        self.defined = set()

    def add_ci(self, path, obj=None, index=None):
        """index: global name -> defining object; a global defined here that the image takes from
        another object (a weak default overridden, e.g. exti.c's EXTIn_Callback) is left out."""
        def elsewhere(title):
            return ":" not in title and index is not None and index.get(title) not in (None, obj)
        node = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
        edge = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"(?: label: "([^"]*)")?')
        for line in open(path):
            m = node.match(line)
            if m:
                fr = re.search(r"\\n(\d+) bytes \(([a-z,]+)\)", m.group(2))
                if fr and not elsewhere(m.group(1)):  # defined here (external references have no size)
                    self.frame[m.group(1)] = int(fr.group(1))
                    self.kind[m.group(1)] = fr.group(2)
                    self.defined.add(m.group(1))
                    self.calls.setdefault(m.group(1), [])
                continue
            m = edge.match(line)
            if m:
                src, dst = m.group(1), m.group(2)
                if elsewhere(src):
                    continue
                if ":" in dst and index is not None and index.get(dst.rsplit(":", 1)[1]) not in (None, obj):
                    dst = dst.rsplit(":", 1)[1]  # a weak default of this unit, overridden in the image
                if dst == "__indirect_call":
                    self.indirect.setdefault(src, []).append(m.group(3) or "?")
                else:
                    self.calls.setdefault(src, []).append(dst)


def kbuild_command(obj):
    cmdfile = os.path.join(os.path.dirname(obj), "." + os.path.basename(obj) + ".cmd")
    if not os.path.exists(cmdfile):
        raise Error("no Kbuild command file %s (build the image first: make firmware-image)" % cmdfile)
    for line in open(cmdfile):
        if line.startswith("cmd_"):
            return line.split(":=", 1)[1].strip()
    raise Error("%s: no cmd_ line" % cmdfile)


def compile_su(obj, work, extra_src=None):
    """Recompiles obj's unit with stack usage and call graph into work; returns the .ci path."""
    argv = shlex.split(kbuild_command(obj))
    out = os.path.join(work, obj.strip("/").replace("/", "_"))
    i = argv.index("-o")
    argv[i + 1] = out
    argv = [a for a in argv if not a.startswith("-Wp,-MD")]
    if extra_src is not None:
        argv[-1] = extra_src
    argv += ["-fstack-usage", "-fcallgraph-info=su"]
    run(argv)
    return out[:-2] + ".ci", argv


def symbol_index(objs):
    """global function symbol -> object (strong definitions over weak ones)."""
    strong, weak = {}, {}
    text = run([TOOLS["nm"], "-A", "--defined-only"] + objs)
    for line in text.splitlines():
        m = re.match(r"(.+\.o):[0-9a-f]+ ([TW]) (\S+)$", line)
        if m:
            (strong if m.group(2) == "T" else weak).setdefault(m.group(3), m.group(1))
    for k, v in weak.items():
        strong.setdefault(k, v)
    return strong


def library_frames(elf):
    """name -> (frame bytes, [direct callees], has_indirect) for every function of the linked image,
    from its disassembly: the sum of every push / vpush / sub sp in it (an upper bound)."""
    dis = run([TOOLS["objdump"], "-d", "--no-show-raw-insn", elf])
    funcs, cur = {}, None
    for line in dis.splitlines():
        m = re.match(r"[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            cur = m.group(1)
            funcs[cur] = [0, [], False, False]
            continue
        if cur is None or "\t" not in line:
            continue
        ins = line.split("\t", 1)[1].strip()
        f = funcs[cur]
        m = re.match(r"(push|stmdb\s+sp!,|vpush)(\.w)?\s*\{([^}]*)\}", ins)
        if m:
            regs = 0
            for part in m.group(3).split(","):
                part = part.strip()
                r = re.match(r"([rsd])(\d+)-[rsd](\d+)", part)
                n = int(r.group(3)) - int(r.group(2)) + 1 if r else 1
                regs += n * (2 if part.startswith("d") else 1)
            f[0] += 4 * regs
        m = re.match(r"sub(w|\.w)?\s+sp, (sp, )?#(\d+)", ins)
        if m:
            f[0] += int(m.group(3))
        elif re.match(r"(sub|mov)\S*\s+sp, (sp, )?r", ins):
            f[3] = True  # a frame the disassembly cannot bound
        m = re.match(r"(bl|blx|b\.w|b)\s+[0-9a-f]+ <([^>+]+)>", ins)
        if m and m.group(1) in ("bl", "blx") or (m and m.group(2) != cur):
            if m:
                f[1].append(m.group(2))
        if re.match(r"blx\s+r", ins):
            f[2] = True
    return funcs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build_dir")
    ap.add_argument("--work", default=None)
    ap.add_argument("--min-margin", type=float, default=25.0)
    ap.add_argument("--jobs", type=int, default=int(os.environ.get("JOBS", "2")))
    a = ap.parse_args()
    build = os.path.abspath(a.build_dir)
    app, cf = os.path.join(build, "app"), os.path.join(build, "cf")
    elf = os.path.join(app, "build", "cf2.elf")
    if not os.path.exists(elf):
        print("firmware-stack: %s not found (build the image first: make firmware-image)" % elf, file=sys.stderr)
        return 2
    work = a.work or os.path.join(build, "stack")
    os.makedirs(work, exist_ok=True)
    errors = []

    objs = []
    for root, _, files in os.walk(app):
        if os.sep + "scripts" in root:
            continue  # upstream's host tools (Kconfig)
        objs += [os.path.join(root, f) for f in files if f.endswith(".o") and f != "built-in.o"]
    ours = sorted(o for o in objs if os.path.relpath(o, app).startswith("src" + os.sep))
    index = symbol_index(objs)
    g = Graph()
    compiled = {}

    def compile_all(todo):
        todo = sorted(set(todo) - set(compiled))
        with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
            for obj, (ci, argv) in zip(todo, ex.map(lambda o: compile_su(o, work), todo)):
                compiled[obj] = argv
                g.add_ci(ci, obj, index)
        rebuild_short()

    def ensure(obj):
        if obj not in compiled:
            compile_all([obj])
    by_short = {}

    def rebuild_short():
        by_short.clear()
        for t in g.defined:
            by_short.setdefault(short(t)[0], []).append(t)
    first = list(ours)
    for isr_parent in ("EXTI9_5_IRQHandler", "EXTI15_10_IRQHandler"):
        if isr_parent in index:
            first.append(index[isr_parent])
    compile_all(first)

    # Entry points from our sources.
    srcs = {}
    for o in ours:
        argv = compiled[o]
        srcs[o] = argv[-3] if argv[-3].endswith(".c") else [x for x in argv if x.endswith(".c")][-1]
    tasks, isrs = [], []
    create = re.compile(r"(xTaskCreate|xTaskCreateStatic)\s*\(\s*(\w+)\s*,\s*([^,]+),\s*([^,]+),|"
                        r"STATIC_MEM_TASK_ALLOC\s*\(\s*(\w+)\s*,\s*([^)]+)\)|"
                        r"STATIC_MEM_TASK_CREATE\s*\(\s*(\w+)\s*,\s*(\w+)\s*,\s*([^,]+),")
    for o, src in srcs.items():
        text = open(src).read()
        alloc = {}
        for m in create.finditer(text):
            if m.group(1):
                tasks.append((o, src, m.group(2), m.group(3).strip(), m.group(4).strip()))
            elif m.group(5):
                alloc[m.group(5)] = m.group(6).strip()
            else:
                if m.group(7) not in alloc:
                    errors.append("%s: STATIC_MEM_TASK_CREATE(%s) without its STATIC_MEM_TASK_ALLOC" % (src, m.group(7)))
                    continue
                tasks.append((o, src, m.group(8), m.group(9).strip(), alloc[m.group(7)]))
    for o in ours:
        for line in run([TOOLS["nm"], "--defined-only", o]).splitlines():
            m = re.match(r"[0-9a-f]+ T ((EXTI\d+_Callback)|(\w+_IRQHandler))$", line)
            if m:
                isrs.append((o, m.group(1)))
    if not tasks:
        errors.append("no task creation found in our sources")

    lib = None

    def resolve(name):
        """a callee title -> defined title(s), compiling its unit if needed; None: a library routine."""
        if name in g.defined:
            return [name]
        if ":" in name and name not in by_short:  # a static function: compile its file's unit
            base = name.split(":")[0][:-2] + ".o"
            for o in objs:
                if os.path.basename(o) == base and o not in compiled:
                    ensure(o)
                    rebuild_short()
            return by_short.get(name)
        obj = index.get(name)
        if obj is not None and obj not in compiled:
            ensure(obj)
            rebuild_short()
        if name in g.defined:
            return [name]
        return None

    rebuild_short()
    memo, onstack, used_keys = {}, [], set()
    lines = {}

    def site_key(site):
        """'path:line:col' of an indirect call -> 'file.c:member'."""
        m = re.match(r"(.+):(\d+):(\d+)$", site)
        if not m:
            raise Error("indirect call without a source location (%s)" % site)
        path, ln, col = m.group(1), int(m.group(2)), int(m.group(3))
        if path not in lines:
            lines[path] = open(path, errors="replace").read().split("\n")
        text = lines[path][ln - 1][col - 1:]
        expr = re.match(r"[(*\s]*([^(]*)", text).group(1)
        expr = re.sub(r"\[[^\]]*\]", "", expr)
        names = re.findall(r"\w+", expr)
        if not names:
            raise Error("%s: cannot read the called pointer in %r" % (site, text))
        return "%s:%s" % (os.path.basename(path), names[-1])

    def lib_worst(name, chain):
        nonlocal lib
        if lib is None:
            lib = library_frames(elf)
        if name not in lib:
            raise Error("%s: not in the image and not compiled (path %s)" % (name, " > ".join(chain)))
        fr, callees, indirect, unbounded = lib[name]
        if indirect or unbounded:
            raise Error("library routine %s: %s (path %s)" % (name, "indirect call" if indirect else "unbounded frame", " > ".join(chain)))
        if name in chain:
            raise Error("recursion in library routine %s" % name)
        best, bp = 0, []
        for c in set(callees):
            w, p = lib_worst(c, chain + [name])
            if w > best:
                best, bp = w, p
        return fr + best, ["%s (%d, lib)" % (name, fr)] + bp

    def removed_libcall(caller, name):
        """A libgcc helper the call graph lists but the linked image has not at all, and the caller's
        linked code (found by its name) never calls: GCC's -fcallgraph-info records a libcall when it
        is first emitted (e.g. __aeabi_ldivmod beside __aeabi_uldivmod in uwb_sr_next_tx's 64-bit
        modulo) and a later pass can remove it. Anything else stays an error."""
        nonlocal lib
        if lib is None:
            lib = library_frames(elf)
        return name.startswith("__aeabi_") and name not in lib and caller in lib and name not in lib[caller][1]

    def worst(title):
        # A function may be on the stack twice only across the fatal path (see FATAL): once outside
        # assertFail and once inside it, where a further assertFail is not followed.
        in_fatal = any(short(t)[1] == FATAL for t, _ in onstack)
        key = (title, in_fatal)
        if key in memo:
            return memo[key]
        if key in onstack:
            cyc = [t for t, _ in onstack[onstack.index(key):]] + [title]
            raise Error("recursion: %s" % " > ".join(short(t)[0] for t in cyc))
        onstack.append(key)
        kind = g.kind.get(title, "static")
        if kind == "dynamic":
            raise Error("%s: dynamic stack frame (alloca / VLA) the tool cannot bound" % short(title)[0])
        sname, base = short(title)
        callees = [c for c in g.calls.get(title, []) if not (in_fatal and short(c)[1] == FATAL)]
        for site in g.indirect.get(title, []):
            key = site_key(site)
            if key not in INDIRECT_TARGETS:
                raise Error("indirect call %s at %s (in %s): not in INDIRECT_TARGETS (add its possible targets)"
                            % (key, os.path.basename(site), sname))
            used_keys.add(key)
            for tgt in INDIRECT_TARGETS[key]:
                hits = by_short.get(tgt) or resolve(tgt)
                if not hits:
                    if tgt.split(":")[-1] == "resetChip":
                        continue  # built without the reset pin (UWB_DECK_B_NO_RESET_PIN)
                    raise Error("INDIRECT_TARGETS[%s]: %s not found" % (key, tgt))
                callees += hits
        best, bp = 0, []
        for c in set(callees):
            hits = resolve(c) if c not in g.defined else [c]
            if hits is None and removed_libcall(base, short(c)[1]):
                continue
            if hits is None:
                w, p = lib_worst(short(c)[1], [sname])
            else:
                w, p = max((worst(h) for h in hits), key=lambda x: x[0])
            if w > best:
                best, bp = w, p
        onstack.pop()
        memo[key] = (g.frame[title] + best, ["%s (%d)" % (sname, g.frame[title])] + bp)
        return memo[key]

    def title_of(name, src):
        cands = [t for t in g.defined if short(t)[1] == name and (":" not in t or os.path.basename(t.rsplit(":", 1)[0]) == os.path.basename(src))]
        if not cands:
            raise Error("entry %s not found in the call graph of %s" % (name, src))
        return cands[0]

    def eval_words(o, src, expr):
        probe = os.path.join(work, "probe_" + os.path.basename(src))
        with open(probe, "w") as f:
            f.write('#include "%s"\n__attribute__((used)) const unsigned long fw22_stack_words_probe = (unsigned long)(%s);\n' % (src, expr))
        argv = shlex.split(kbuild_command(o))
        i = argv.index("-o")
        argv[i + 1] = probe[:-2] + ".o"
        argv = [x for x in argv if not x.startswith("-Wp,-MD")]
        argv[-1] = probe
        run(argv)
        dump = run([TOOLS["objdump"], "-s", "-j", ".rodata.fw22_stack_words_probe", probe[:-2] + ".o"])
        m = re.search(r"^ 0000 ([0-9a-f]{8})", dump, re.M)
        if not m:
            raise Error("cannot evaluate the stack depth %s of %s" % (expr, src))
        return int.from_bytes(bytes.fromhex(m.group(1)), "little")

    def discover(roots):
        """Compiles, level by level and in parallel, every unit on a path from roots."""
        while True:
            seen, todo, wanted = set(), list(roots), set()
            while todo:
                t = todo.pop()
                if t in seen:
                    continue
                seen.add(t)
                callees = list(g.calls.get(t, []))
                for site in g.indirect.get(t, []):
                    callees += INDIRECT_TARGETS.get(site_key(site), [])
                for c in callees:
                    if c in g.defined:
                        todo.append(c)
                    elif c in by_short:
                        todo += by_short[c]
                    elif ":" in c:
                        base = c.split(":")[0][:-2] + ".o"
                        wanted |= {o for o in objs if os.path.basename(o) == base and o not in compiled}
                    elif index.get(short(c)[1]) is not None and index[short(c)[1]] not in compiled:
                        wanted.add(index[short(c)[1]])
            if not wanted:
                return
            compile_all(wanted)

    rows = []
    try:
        roots = [title_of(fn, src) for o, src, fn, name, expr in tasks]
        roots += [t for t in g.defined if short(t)[1].endswith("IRQHandler")]
        discover(roots)
        for o, src, fn, name, expr in tasks:
            t = title_of(fn, src)
            w, path = worst(t)
            words = eval_words(o, src, expr)
            rows.append(("task %s (%s, %s words)" % (fn, name.strip('"'), expr), w + CONTEXT_BYTES, words * 4, path,
                         "+ %d B context (FreeRTOS ARM_CM4F switch-out frame)" % CONTEXT_BYTES))
        if isrs:
            nm = run([TOOLS["nm"], elf])
            syms = {m.group(2): int(m.group(1), 16) for m in re.finditer(r"^([0-9a-f]+) \w (\w+)$", nm, re.M)}
            if "_estack" not in syms or "_ebss" not in syms:
                raise Error("_estack / _ebss not in %s" % elf)
            msp = syms["_estack"] + 1 - syms["_ebss"]
        for o, cb in isrs:
            callers = [s for s, cs in g.calls.items() if any(short(c)[1] == cb for c in cs) and s != cb]
            # upstream's IRQ handler that calls the callback (exti.c)
            callers = [s for s, cs in g.calls.items() if any(short(c)[1] == cb for c in cs) and short(s)[1].endswith("IRQHandler")]
            if not callers:
                callers = [title_of(cb, srcs[o])]
            for c in callers:
                w, path = worst(c)
                rows.append(("irq %s > %s" % (short(c)[1], cb), w + EXCEPTION_FRAME_BYTES, msp, path,
                             "+ %d B nested exception frame; main stack = _estack - _ebss (shared by every ISR)" % EXCEPTION_FRAME_BYTES))
        # Every address-taken function of ours is reachable only through the table (or is an entry).
        listed = set(ADDRESS_TAKEN_NOT_CALLED_INDIRECTLY) | {t for v in INDIRECT_TARGETS.values() for t in v}
        for o in ours:
            src = os.path.basename(srcs[o])
            rel = run([os.environ.get("READELF", "arm-none-eabi-readelf"), "-rW", o])
            for line in rel.splitlines():
                m = re.match(r"[0-9a-f]+\s+[0-9a-f]+\s+(R_ARM_ABS32|R_ARM_THM_MOVW_ABS_NC|R_ARM_THM_MOVT_ABS)\s+[0-9a-f]+\s+(\S+)", line)
                if not m:
                    continue
                name = m.group(2)
                ttl = [t for t in g.defined if short(t)[1] == name and
                       (os.path.basename(t.rsplit(":", 1)[0]) == src if ":" in t else index.get(name) == o)]
                if not ttl:
                    continue  # data, or a function of another unit (checked there)
                sname = short(ttl[0])[0]
                if sname not in listed and short(ttl[0])[1] not in listed and not re.match(r"EXTI\d+_Callback", name):
                    errors.append("%s: address of %s taken but no INDIRECT_TARGETS entry lists it" % (src, sname))
    except Error as e:
        errors.append(str(e))

    low = False
    print("%-46s %10s %10s %8s" % ("entry", "worst B", "stack B", "margin"))
    for name, w, stack, path, note in rows:
        margin = 100.0 * (stack - w) / w if w > 0 else float("inf")
        flag = "" if margin >= a.min_margin else "   << below %.0f %%" % a.min_margin
        low |= margin < a.min_margin
        print("%-46s %10d %10d %7.1f%%%s" % (name, w, stack, margin, flag))
        print("    path: %s %s" % (" > ".join(path), note))
    print("firmware-stack: %d units compiled with -fstack-usage -fcallgraph-info (upstream's flags, %s)" % (len(compiled), work))
    for e in errors:
        print("firmware-stack: ERROR: %s" % e, file=sys.stderr)
    if errors or low:
        print("firmware-stack: FAILED (%s)" % ("errors" if errors else "margin below %.0f %%" % a.min_margin), file=sys.stderr)
        return 1
    print("firmware-stack: every margin >= %.0f %%" % a.min_margin)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Error as e:
        print("firmware-stack: ERROR: %s" % e, file=sys.stderr)
        sys.exit(1)
