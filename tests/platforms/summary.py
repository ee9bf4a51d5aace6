#!/usr/bin/env python3
"""The tables of target/platforms-test/summary.md (docs/platforms.md quotes them), from the JSON
lines tests/platforms/run collects (compare.py --json, libm_calls.py --json, the state sizes).

    summary.py RESULTS.jsonl
"""

from __future__ import annotations

import json
import sys


def main() -> int:
    rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
    print("Windows (wine) against Linux, experiment 1, every output after each of 36000 steps:")
    print()
    print("| identifier_model | F | largest other difference (output) | its spread | outputs above 1e-9 | above 1e-15 | steps bit-identical | result |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        if not r["label"].endswith("Windows vs Linux"):
            continue
        m = r["label"].split()[0].split("=")[1]
        others = {k: v for k, v in r["max"].items() if k != "F"}
        worst = max(others, key=others.get)
        above = sum(1 for v in r["max"].values() if v > 1e-15)
        spread = r["spread"][worst] if r.get("spread") else float("nan")
        result = "FAIL: " + ", ".join(r["failed"]) if r["failed"] else "ok"
        print(f"| {m} | {r['max']['F']:.2e} | {others[worst]:.2e} ({worst}) | {spread:.2e} | "
              f"{len(r['over_tolerance'])} of {r['outputs']} | {above} of {r['outputs']} | "
              f"{r['identical_steps']} of {r['steps']} | {result} |")
    libm = [r for r in rows if r["label"].startswith("libm")]
    if libm:
        print()
        print("The C-library calls of the Linux run, evaluated by both platforms (identifier_model 1 / 2 / 3):")
        print()
        print("| function | calls | results that differ on Windows | largest difference |")
        print("|---|---|---|---|")
        for name in sorted({f for r in libm for f in r["functions"]}):
            per = [r["functions"].get(name, {"calls": 0, "differ": 0, "max_ulp": 0}) for r in libm]
            print(f"| {name} | {' / '.join(str(p['calls']) for p in per)} | "
                  f"{' / '.join(str(p['differ']) for p in per)} | {max(p['max_ulp'] for p in per)} ulp |")
    print()
    print("| check | result |")
    print("|---|---|")
    for r in rows:
        label = r["label"]
        if label.startswith("state"):
            print(f"| identifier_model={label[5:]} serialized state | {r['size_linux']} bytes (Linux), "
                  f"{r['size_windows']} (Windows), {r['bytes_differ']} bytes differ |")
        elif "->" in label or "state taken" in label:
            status = "FAIL" if r["failed"] else "ok"
            if r["differing_values"] == 0:
                detail = f"bit for bit ({r['steps']} steps)"
            else:
                detail = (f"largest difference {max(r['max'].values()):.2e} (F {r['max']['F']:.2e}), "
                          f"{r['identical_steps']} of {r['steps']} steps bit-identical")
            print(f"| {label} | {status}: {detail} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
