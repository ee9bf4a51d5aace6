#!/usr/bin/env python3
"""The tables of target/platforms-test/summary.md (docs/platforms.md quotes them), from the JSON
lines tests/platforms/run collects (compare.py --json, the harness's numbers, the state sizes,
the final states, the search for MinGW's fma).

    summary.py RESULTS.jsonl
"""

from __future__ import annotations

import json
import sys


def model(label: str) -> str:
    return label.split()[0].split("=")[1]


def main() -> int:
    rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]

    harness = [r for r in rows if r["label"].startswith("harness")]
    if harness:
        print("benches/harness.c, experiment 1, Windows (wine) against Linux (its inputs from each platform's "
              "own sin/cos):")
        print()
        print("| identifier_model | checksum (Linux) | checksum (Windows) | relative difference | final F, relative difference |")
        print("|---|---|---|---|---|")
        for r in harness:
            print(f"| {r['model']} | {r['checksum_linux']!r} | {r['checksum_windows']!r} | {r['checksum_rel']:.2e} | "
                  f"{r['final_F_rel']:.2e} |")
        print()

    print("Windows (wine) against Linux, experiment 1, every output after every step, the same input bits "
          "(compare.py --exact):")
    print()
    print("| identifier_model | steps bit-identical | values differing | result |")
    print("|---|---|---|---|")
    for r in rows:
        if r["label"].endswith("Windows vs Linux"):
            result = "FAIL: " + ", ".join(r["failed"]) if r["failed"] else "ok, bit for bit"
            print(f"| {model(r['label'])} | {r['identical_steps']} of {r['steps']} | "
                  f"{r['differing_values']} of {r['steps'] * r['outputs']} | {result} |")

    controls = [r for r in rows if "negative control" in r["label"]]
    if controls:
        print()
        print("Negative controls, each of which the same comparison must fail:")
        print()
        print("| identifier_model | against the Linux run | steps bit-identical | values differing | first at step | "
              "largest relative difference | result |")
        print("|---|---|---|---|---|---|---|")
        for r in controls:
            what = r["label"].split("(", 1)[1].rstrip(")")
            largest = max(r["max"].values())
            result = "fails, as it must" if r["failed"] else "PASSES: the comparison is blind"
            print(f"| {model(r['label'])} | {what} | {r['identical_steps']} of {r['steps']} | "
                  f"{r['differing_values']} of {r['steps'] * r['outputs']} | {r['first_differing_step']} | "
                  f"{largest:.2g} | {result} |")

    states = {r["label"][5:]: r for r in rows if r["label"].startswith("state")}
    continuations = {r["label"]: r for r in rows if "->" in r["label"] and not r["label"].startswith("final")}
    finals = {r["label"][len("final state "):]: r for r in rows if r["label"].startswith("final state")}
    if states:
        print()
        print("The FMU state serialized after step 18000, and the rest of the run from it (each cell: the "
              "continuation against the uninterrupted run that wrote the state, and its final state):")
        print()
        ways = ["Linux state -> Linux", "Windows state -> Windows", "Windows state -> Linux", "Linux state -> Windows"]
        print(f"| identifier_model | bytes (Linux / Windows) | bytes differing | {' | '.join(ways)} |")
        print("|---|---|---|" + "---|" * len(ways))
        for m, r in states.items():
            cells = []
            for way in ways:
                label = f"identifier_model={m} {way}"
                c, f = continuations.get(label), finals.get(label)
                if c is None:
                    cells.append("not run")
                    continue
                cell = (f"bit for bit ({c['steps']} steps)" if c["differing_values"] == 0 and not c["failed"]
                        else f"FAIL: {c['differing_values']} values differ")
                cell += ", final state the same bytes" if f and f["same"] else ", FAIL: final state other bytes"
                cells.append(cell)
            print(f"| {m} | {r['size_linux']} / {r['size_windows']} | {r['bytes_differ']} | {' | '.join(cells)} |")

    taken = [r for r in rows if "state taken" in r["label"]]
    if taken:
        print()
        print("| taking the FMU state on the way (run with --save and --final against a plain run) | result |")
        print("|---|---|")
        for r in taken:
            result = f"bit for bit ({r['steps']} steps)" if r["differing_values"] == 0 else (
                f"FAIL: {r['differing_values']} values differ")
            print(f"| {r['label']} | {result} |")

    for r in rows:
        if r["label"] == "fma":
            print()
            found = "found" if r.get("control_found") else "NOT found"
            print(f"MinGW-w64's fma (libmingwex's, {r['code_bytes']} bytes of code): "
                  f"{'IN the DLL' if r['mingwex_linked'] else 'not in the DLL'} "
                  f"({found} in the control, tests/platforms/fma.c built with MinGW); "
                  f"not correctly rounded in {r['mingwex_wrong']} of {r['calls']} calls (glibc's: {r['glibc_wrong']}).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
