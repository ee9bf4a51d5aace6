#!/usr/bin/env python3
"""Which C-library function gives other bits on the other platform: reads the calls the Linux
binary made (tests/platforms/libm.c's recorder) and the results of the same calls evaluated by the
Linux and the Windows C libraries, prints per function how many results differ and by how many
ulp at most, and fails if the replay on Linux does not give back what the run got.

    libm_calls.py CALLS LINUX_RESULTS WINDOWS_RESULTS [--label TEXT] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import struct
import sys
from pathlib import Path

RECORD = struct.Struct("<cddd")  # function (e, m, p), two arguments, result
NAMES = {b"e": "exp", b"m": "expm1", b"p": "pow"}


def bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", x))[0]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("calls", type=Path)
    parser.add_argument("linux", type=Path)
    parser.add_argument("windows", type=Path)
    parser.add_argument("--label", default="")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    calls, lin, win = (p.read_bytes() for p in (args.calls, args.linux, args.windows))
    if not (len(calls) == len(lin) == len(win)) or len(calls) % RECORD.size:
        print(f"libm_calls.py: {args.label}: the three files do not have the same records", file=sys.stderr)
        return 1
    stats: dict[str, dict] = {}
    for i in range(len(calls) // RECORD.size):
        f, a, b, y = RECORD.unpack_from(calls, i * RECORD.size)
        yl = RECORD.unpack_from(lin, i * RECORD.size)[3]
        yw = RECORD.unpack_from(win, i * RECORD.size)[3]
        s = stats.setdefault(NAMES[f], {"calls": 0, "differ": 0, "max_ulp": 0, "first": None})
        s["calls"] += 1
        if bits(yl) != bits(y):
            print(f"libm_calls.py: {args.label}: the replayed {NAMES[f]}({a!r}) is not what the run got", file=sys.stderr)
            return 1
        if bits(yl) != bits(yw):
            s["differ"] += 1
            s["max_ulp"] = max(s["max_ulp"], abs(bits(yl) - bits(yw)))
            if s["first"] is None:
                s["first"] = i
    for name, s in sorted(stats.items()):
        print(f"    {args.label}: {name}: {s['calls']} calls, {s['differ']} results differ on Windows"
              + (f" (at most {s['max_ulp']} ulp; the first at call {s['first']})" if s["differ"] else ""))
    if args.json:
        with args.json.open("a") as out:
            out.write(json.dumps({"label": f"libm {args.label}", "functions": stats}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
