#!/bin/sh
# Cost of one ci fusion on deck B (uwbB.scheme 5; firmware/README.md, "ci on the drone") on the
# Cortex-M4F, estimated from the compiled code of the cf2 image that `make firmware-image` built
# (build/firmware-image/app/build/cf2.elf: upstream's -Os, the patch applied): the disassembly of
# every function on the path, each instruction weighted with the Cortex-M4 timings of
# scripts/experiments/auth_cost.sh (ALU 1, LDR/STR 2, LDRD/STRD 3, LDM/STM/PUSH/POP 1 + registers
# (+3 when PC is loaded), every branch 4 as if taken) plus the FPU's (VDIV/VSQRT 14, VLDR/VSTR 2,
# VPUSH/VPOP 1 + registers, other VFP 1), each function counted whole once per call (an upper bound
# for functions with branches); no ARM simulator: counted from the disassembly, not run.
#   deck B, per range: uwb_range_step_ci > uwb_range_step > uwb_scheme_range_meas (CU), then
#     uwb_directional_variance (s) and uwb_ci_range_var > uwb_ci_omega: 2 + 48 + 1 calls of ci_log_det_ratio, each 3 logf (newlib: logf >
#     __ieee754_logf); uwb_ci_omega's own code counted whole 48 times (its loop: upper bound);
#   the estimator, when it applies it: kalmanCoreScaleCovariance counted whole 45 times (its loop over
#     the 45 entries of the symmetric P: upper bound; the distance update itself is upstream's, CU's).
# Usage: scripts/experiments/ci_cost.sh [cf2.elf]   (from the repository root, after make firmware-image)
set -eu
elf=${1:-build/firmware-image/app/build/cf2.elf}
[ -f "$elf" ] || { echo "ci_cost: $elf not found (run make firmware-image first)" >&2; exit 2; }
command -v arm-none-eabi-objdump >/dev/null 2>&1 || { echo "ci_cost: arm-none-eabi-objdump not found" >&2; exit 2; }
tmp=${TMPDIR:-/tmp}/uwbsim_ci_cost_$$
mkdir -p "$tmp"
trap 'rm -rf "$tmp"' EXIT
arm-none-eabi-objdump -d "$elf" > "$tmp/cf2.dis"
python3 - "$tmp/cf2.dis" <<'PY'
import re, sys
want = ['uwb_range_step_ci', 'uwb_range_step', 'uwb_scheme_range_meas', 'directional_variance_clamped',
        'uwb_directional_variance', 'uwb_ci_range_var', 'uwb_ci_omega', 'ci_log_det_ratio', 'logf', '__ieee754_logf',
        'kalmanCoreScaleCovariance']
inlinable = ('directional_variance_clamped', 'uwb_directional_variance', 'uwb_ci_range_var')  # may be inlined
out, cur = {}, None
for line in open(sys.argv[1]):
    m = re.match(r'^[0-9a-f]+ <([^>]+)>:', line)
    if m:
        cur = m.group(1) if m.group(1) in want else None
        if cur: out[cur] = []
        continue
    m = re.match(r'^\s+[0-9a-f]+:\s+(?:[0-9a-f]{4}\s?){1,2}\s+(\S+)\s*(.*)$', line)
    if m and cur:
        out[cur].append((m.group(1), m.group(2)))
def nregs(args):
    regs = args[args.find('{') + 1:args.find('}')]
    n = 0
    for r in regs.split(','):
        r = r.strip()
        if '-' in r:
            a, b = r.split('-'); n += int(re.sub(r'\D', '', b)) - int(re.sub(r'\D', '', a)) + 1
        elif r: n += 1
    return n, regs
def cycles(ins):
    c = 0
    for op, args in ins:
        o = op.split('.')[0]
        if o in ('vdiv', 'vsqrt'): c += 14
        elif o in ('vldr', 'vstr'): c += 2
        elif o in ('vpush', 'vpop', 'vldmia', 'vstmia', 'vldmdb', 'vstmdb', 'vldm', 'vstm'): c += 1 + nregs(args)[0]
        elif o in ('ldrd', 'strd'): c += 3
        elif o in ('push', 'pop', 'ldmia', 'stmdb', 'ldm', 'stm', 'stmia', 'ldmdb'):
            n, regs = nregs(args); c += 1 + n + (3 if 'pc' in regs else 0)
        elif o.startswith('ldr') or o.startswith('str'): c += 2
        elif o in ('b', 'bl', 'bx', 'blx', 'cbz', 'cbnz') or re.match(r'^b(eq|ne|cs|cc|mi|pl|hi|ls|ge|lt|gt|le|hs|lo|vs|vc)$', o): c += 4
        else: c += 1
    return c
C = {k: cycles(v) for k, v in out.items()}
print('M4 cycles (each function once, whole, -Os): ' + ', '.join('%s %d' % (k, C[k]) for k in want if k in C))
missing = [k for k in want if k not in C and k not in inlinable]
if missing:
    sys.exit('ci_cost: not in the image: ' + ', '.join(missing))
log = C['logf'] + C['__ieee754_logf']
ratio = C['ci_log_det_ratio'] + 3 * log
omega = 51 * ratio + 48 * C['uwb_ci_omega']
step = C['uwb_range_step_ci'] + C['uwb_range_step'] + C['uwb_scheme_range_meas'] + sum(C.get(k, 0) for k in inlinable)
scale = 45 * C['kalmanCoreScaleCovariance']
total = step + omega + scale
print('one ci fusion: step %d + omega %d (51 x (log-det ratio %d with 3 logf of %d) + 48 x uwb_ci_omega) + P scale %d (45 x)'
      % (step, omega, C['ci_log_det_ratio'], log, scale))
print('  = %d cycles (upper bound) = %.0f us at 168 MHz; at 10 fused ranges/s %.2f %% of the CPU'
      % (total, total / 168.0, 100.0 * 10 * total / 168e6))
PY
