#!/usr/bin/env python3
"""The PIL replay's comparisons and cost (scripts/embedded.sh), on the records of
embedded/pil_record.hpp.

    pil_compare.py compare EXPECTED ACTUAL LABEL
        Tick by tick, bit for bit. Prints the ticks compared and either "bit-identical" or,
        per differing field, the first differing tick, the number of ticks and the largest
        difference in units in the last place (ulp) and relative terms. Exit status 0 when
        identical, 1 otherwise, 2 when the files cannot be compared (sizes).
    pil_compare.py bounded EXPECTED ACTUAL LABEL
        The same report, but only a difference in a discrete field (flags, phase, abort
        reason, controller status, QP iterations) fails: for two builds whose rounding
        differs (Eigen's SSE2 kernels against its scalar code), the decisions must agree
        and the doubles' differences are reported as the bound.
    pil_compare.py libm HOST TARGET
        The sweep of embedded/app/libm_probe.cpp: per function, how many of the arguments
        give other bits on the target (newlib) than on the host (glibc), and by how many ulp
        at most. Exit status 0 (a report, not a check).
    pil_compare.py cost OUTPUTS COST OVERHEAD SHIFT LABEL
        Instructions per Ecu::tick from the target's SysTick counts (COST, one uint32 per
        tick; OVERHEAD the counts of the two clock reads alone): SysTick runs at 25 MHz of
        QEMU's virtual time and -icount shift=SHIFT makes one instruction 2^SHIFT ns, so an
        instruction is 2^SHIFT / 40 counts. Prints mean and max over all ticks and over the
        ticks in which the controller steps (phase sync_ia or sync_iw).
"""
import math
import struct
import sys

OUTPUT_BYTES = 320
DOUBLES = (["engine_request_Nm"] + [f"brake_request_Nm[{k}]" for k in range(4)]
           + [f"est_omega_radps[{k}]" for k in range(4)] + [f"est_force_N[{k}]" for k in range(4)]
           + ["est_speed_mps", "est_accel_mps2"] + [f"ref_omega_radps[{k}]" for k in range(4)]
           + ["ref_avg_rate_radps2"] + [f"u_min[{k}]" for k in range(5)]
           + [f"u_max[{k}]" for k in range(5)] + [f"u_request[{k}]" for k in range(5)]
           + ["t_active_s", "act_engine_residual_Nm", "act_brake_residual_Nm"])
BYTES = (["engine_override"] + [f"lock_request[{k}]" for k in range(3)]
         + ["phase", "abort_reason", "controller_status", "estimate_held", "ia_locked_model"])
FORMAT = "<" + "d" * len(DOUBLES) + "i" + "B" * len(BYTES)
NAMES = DOUBLES + ["qp_iterations"] + BYTES
assert len(DOUBLES) == 38 and struct.calcsize(FORMAT) <= OUTPUT_BYTES


def ordered(x):
    """The double's bits as an integer that orders like the doubles (for ulp distances)."""
    (i,) = struct.unpack("<q", struct.pack("<d", x))
    return i if i >= 0 else -(i & 0x7FFFFFFFFFFFFFFF)


def compare(expected_path, actual_path, label, strict=True):
    expected = open(expected_path, "rb").read()
    actual = open(actual_path, "rb").read()
    if len(expected) % OUTPUT_BYTES or len(expected) != len(actual) or not expected:
        print(f"pil: {label}: cannot compare ({len(expected)} vs {len(actual)} bytes)")
        return 2
    ticks = len(expected) // OUTPUT_BYTES
    if expected == actual:
        print(f"pil: {label}: {ticks} ticks, bit-identical")
        return 0
    diffs = {}
    for t in range(ticks):
        a = expected[t * OUTPUT_BYTES:(t + 1) * OUTPUT_BYTES]
        b = actual[t * OUTPUT_BYTES:(t + 1) * OUTPUT_BYTES]
        if a == b:
            continue
        va = struct.unpack_from(FORMAT, a)
        vb = struct.unpack_from(FORMAT, b)
        for k, (x, y) in enumerate(zip(va, vb)):
            same = (struct.pack("<d", x) == struct.pack("<d", y)) if k < len(DOUBLES) else x == y
            if same:
                continue
            d = diffs.setdefault(NAMES[k], {"first": t, "ticks": 0, "ulp": 0, "rel": 0.0})
            d["ticks"] += 1
            if k < len(DOUBLES) and math.isfinite(x) and math.isfinite(y):
                d["ulp"] = max(d["ulp"], abs(ordered(x) - ordered(y)))
                scale = max(abs(x), abs(y))
                d["rel"] = max(d["rel"], abs(x - y) / scale if scale else 0.0)
            else:
                d["ulp"] = -1
    differing = sum(1 for t in range(ticks) if expected[t * OUTPUT_BYTES:(t + 1) * OUTPUT_BYTES]
                    != actual[t * OUTPUT_BYTES:(t + 1) * OUTPUT_BYTES])
    discrete = [name for name in diffs if name not in DOUBLES]
    print(f"pil: {label}: {ticks} ticks, {differing} differ"
          + ("" if strict else f"; discrete fields identical: {'no' if discrete else 'yes'}"))
    for name, d in sorted(diffs.items(), key=lambda kv: kv[1]["first"]):
        print(f"pil:   {name}: first tick {d['first']}, {d['ticks']} ticks, "
              f"max {d['ulp']} ulp, max relative {d['rel']:.3g}")
    return 1 if strict or discrete else 0


PHASE_OFFSET = 8 * len(DOUBLES) + 4 + 4  # after qp_iterations, engine_override, lock_request
SYNC_PHASES = (1, 2)


def cost(outputs_path, cost_path, overhead, shift, label):
    outputs = open(outputs_path, "rb").read()
    counts = open(cost_path, "rb").read()
    ticks = len(outputs) // OUTPUT_BYTES
    if len(counts) != 4 * ticks or ticks == 0:
        print(f"cost: {label}: {len(counts)} bytes of counts for {ticks} ticks")
        return 2
    per_instruction = 2.0 ** int(shift) / 40.0
    instr = [(c - int(overhead)) / per_instruction for c in struct.unpack(f"<{ticks}I", counts)]
    sync = [n for t, n in enumerate(instr)
            if outputs[t * OUTPUT_BYTES + PHASE_OFFSET] in SYNC_PHASES]
    line = (f"cost: {label}: instructions per tick mean {sum(instr) / ticks:.0f} "
            f"max {max(instr):.0f}")
    if sync:
        line += (f"; synchronizing ({len(sync)} ticks) mean {sum(sync) / len(sync):.0f} "
                 f"max {max(sync):.0f}")
    print(line)
    return 0


def libm(host_path, target_path):
    host = open(host_path, "rb").read()
    target = open(target_path, "rb").read()
    n = len(host) // 16
    if len(host) != len(target) or n == 0:
        print(f"libm: cannot compare ({len(host)} vs {len(target)} bytes)")
        return 2
    for j, name in enumerate(("sin on [-0.5, 0.5]", "exp on [-10, 0]")):
        a = struct.unpack_from(f"<{n}d", host, 8 * n * j)
        b = struct.unpack_from(f"<{n}d", target, 8 * n * j)
        ulps = [abs(ordered(x) - ordered(y)) for x, y in zip(a, b)]
        differ = sum(1 for u in ulps if u)
        print(f"libm: {name}: newlib vs glibc differ at {differ} of {n} arguments, "
              f"max {max(ulps)} ulp")
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "libm":
        sys.exit(libm(*sys.argv[2:4]))
    if len(sys.argv) == 5 and sys.argv[1] in ("compare", "bounded"):
        sys.exit(compare(*sys.argv[2:5], strict=sys.argv[1] == "compare"))
    if len(sys.argv) == 7 and sys.argv[1] == "cost":
        sys.exit(cost(*sys.argv[2:7]))
    print(__doc__)
    sys.exit(2)
