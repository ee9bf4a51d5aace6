#!/usr/bin/env python3
"""Compares two output files of tests/platforms/fmucheck (a header line of output names, then one
row of little-endian doubles per step).

    compare.py A B [--skip-a N] [--skip-b N] [--exact | --tolerance REL] [--label TEXT] [--json FILE]

Rows are paired after skipping the first N of A and of B (a `resume` file starts at step K).
The relative difference of two values a, b is |a - b| / max(|a|, |b|) (0 when they are equal,
infinite when only one is NaN); an output's difference is the largest over the steps.

--exact: any value whose bits differ fails (a last-bit difference, -0.0 against 0.0, another NaN
payload); tests/platforms/run compares the Windows binary with the Linux binary this way.
Otherwise an output fails when its difference is above REL (--tolerance, default 1e-9); values
whose relative difference is 0 (-0.0 against 0.0, two NaNs) do not fail it.

Every output with a difference above 1e-15 is listed with its largest difference, where it
occurs and how many values differ. --json appends one JSON line with the per-output numbers
(tests/platforms/run builds its summary from them). Exit status 0 when no output fails, 1 when
one does, 2 on a file error.
"""

from __future__ import annotations

import argparse
import json
import math
import struct
import sys
from pathlib import Path

REPORTED = 1e-15


def read(path: Path) -> tuple[list[str], bytes]:
    data = path.read_bytes()
    end = data.find(b"\n")
    if end < 0:
        print(f"compare.py: {path}: no header line", file=sys.stderr)
        sys.exit(2)
    names = data[:end].decode().split()
    body = data[end + 1 :]
    if not names or len(body) % (8 * len(names)):
        print(f"compare.py: {path}: {len(body)} bytes is not a whole number of rows of {len(names)}", file=sys.stderr)
        sys.exit(2)
    return names, body


def relative(a: float, b: float) -> float:
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    if math.isnan(a) or math.isnan(b):
        return math.inf
    return abs(a - b) / max(abs(a), abs(b))


class Difference:
    """Per output: the largest relative difference, its step and values, how many values differ
    and how many by more than REPORTED; and how many steps are bit-identical."""

    def __init__(self, n: int):
        self.worst = [0.0] * n
        self.at = [-1] * n
        self.values = [(0.0, 0.0)] * n
        self.differing = [0] * n
        self.reported = [0] * n
        self.identical_steps = 0
        self.first = None


def differences(body_a: bytes, body_b: bytes, n: int, skip_a: int, skip_b: int, rows: int) -> Difference:
    row = 8 * n
    unpack = struct.Struct(f"<{n}d").unpack_from
    bits = struct.Struct(f"<{n}Q").unpack_from
    d = Difference(n)
    for r in range(rows):
        oa, ob = (skip_a + r) * row, (skip_b + r) * row
        if body_a[oa : oa + row] == body_b[ob : ob + row]:
            d.identical_steps += 1
            continue
        va, vb = unpack(body_a, oa), unpack(body_b, ob)
        ba, bb = bits(body_a, oa), bits(body_b, ob)
        for i in range(n):
            # a value differs when its bits do (0.0 and -0.0, two NaNs' payloads), whatever
            # its relative difference (0 for those)
            if ba[i] == bb[i]:
                continue
            rel = relative(va[i], vb[i])
            d.differing[i] += 1
            if d.first is None:
                d.first = skip_a + r
            if rel > REPORTED:
                d.reported[i] += 1
            if rel > d.worst[i] or d.at[i] < 0:
                d.worst[i], d.at[i], d.values[i] = rel, skip_a + r, (va[i], vb[i])
    return d


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--skip-a", type=int, default=0)
    parser.add_argument("--skip-b", type=int, default=0)
    parser.add_argument("--exact", action="store_true", help="every value bit for bit")
    parser.add_argument("--tolerance", type=float, default=1e-9, help="relative difference always allowed")
    parser.add_argument("--label", default="", help="printed before the result")
    parser.add_argument("--json", type=Path, help="append the per-output numbers as one JSON line")
    args = parser.parse_args()

    names, body_a = read(args.a)
    names_b, body_b = read(args.b)
    label = f"{args.label}: " if args.label else ""
    if names != names_b:
        print(f"{label}FAIL: the files have different outputs")
        return 1
    n = len(names)
    row = 8 * n
    rows = len(body_a) // row - args.skip_a
    if rows != len(body_b) // row - args.skip_b or rows <= 0:
        print(f"{label}FAIL: {rows} rows against {len(body_b) // row - args.skip_b}")
        return 1
    d = differences(body_a, body_b, n, args.skip_a, args.skip_b, rows)

    failed = [i for i in range(n) if (d.differing[i] if args.exact else d.worst[i] > args.tolerance)]
    over_tolerance = [i for i in range(n) if d.worst[i] > args.tolerance]
    total = sum(d.differing)
    rule = "bit for bit" if args.exact else f"limit {args.tolerance:g}"
    print(
        f"{label}{'FAIL' if failed else 'ok'}: {rows} steps x {n} outputs, {d.identical_steps} steps bit-identical, "
        f"{total} of {rows * n} values differ"
        + (f" (first at step {d.first})" if d.first is not None else "")
        + (f", largest relative difference {max(d.worst):.3g}" if total else "")
        + (f", {len(over_tolerance)} outputs above {args.tolerance:g}" if over_tolerance and not args.exact else "")
        + f" [{rule}]"
    )
    for i in sorted(range(n), key=lambda i: -d.worst[i]):
        if d.worst[i] <= REPORTED:
            continue
        a, b = d.values[i]
        print(
            f"    {names[i]:<20} max rel {d.worst[i]:.3e} at step {d.at[i]} ({a!r} vs {b!r}); {d.differing[i]} values "
            f"differ, {d.reported[i]} by more than {REPORTED:g}"
            + ("  FAIL" if i in failed else "")
        )
    if args.json:
        with args.json.open("a") as f:
            f.write(
                json.dumps(
                    {
                        "label": args.label,
                        "steps": rows,
                        "outputs": n,
                        "identical_steps": d.identical_steps,
                        "differing_values": total,
                        "max": dict(zip(names, d.worst)),
                        "differing": dict(zip(names, d.differing)),
                        "exact": args.exact,
                        "first_differing_step": d.first,
                        "over_tolerance": [names[i] for i in over_tolerance],
                        "failed": [names[i] for i in failed],
                    }
                )
                + "\n"
            )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
