#!/usr/bin/env python3
"""Checks that the FMI 2.0 and 3.0 headers mean the same thing on x86-64 and arm64 Linux and on
x86-64 and arm64 macOS, the claim behind the macOS build: bindgen cannot read zig's darwin
headers, so packaging/build_fmu.py has fmi-sys's bindings generated for the Linux target of the
same architecture and compiles them for macOS.

    tests/platforms/fmi_layouts.py [--zig "python -m ziglang"] [--headers DIR]

For every fmi2*/fmi3* typedef of fmi2Functions.h and fmi3Functions.h (the names fmi-sys's
bindgen allow-list keeps), as clang's AST gives them for x86_64-linux-gnu: its size and alignment,
whether it is signed (integer and enum types), the offset and size of every field of the
structs, the value of every enum constant, and the text of every function type and function
declaration. The numbers are measured by a probe compiled and run here (x86_64 Linux) and
asserted (_Static_assert) in a file compiled by zig cc for each of the other targets with that
target's own headers (zig's macOS libc headers); the texts are compared through each target's
AST. The signedness of plain `char` (fmi2Char, fmi2Byte, fmi3Char) differs between arm64 Linux
(unsigned) and everything else and is reported, not counted: bindgen writes it as c_char, which
Rust resolves for the target being compiled, not for the one the bindings were made for.

Last, a deliberately false assertion must fail to compile for each target, so that a compiler
that checks nothing cannot pass this test. Exit status 0 when everything agrees, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = "x86_64-linux-gnu"
TARGETS = ["aarch64-linux-gnu", "x86_64-macos", "aarch64-macos"]
# (header, its directory in fmi-sys)
HEADERS = [("fmi2Functions.h", "fmi-standard2/headers"), ("fmi3Functions.h", "fmi-standard3/headers")]
INTEGERS = {
    "char", "signed char", "unsigned char", "short", "unsigned short", "int", "unsigned int",
    "long", "unsigned long", "long long", "unsigned long long", "bool", "_Bool",
}


def fail(message: str) -> None:
    print(f"fmi_layouts: error: {message}", file=sys.stderr)
    sys.exit(1)


def zig_command(given: str | None) -> list[str]:
    if given:
        return shlex.split(given)
    venv = ROOT / "target" / "release-venv" / "bin" / "python"
    if venv.exists():
        return [str(venv), "-m", "ziglang"]
    if shutil.which("zig"):
        return ["zig"]
    fail("no zig: give --zig, put zig on PATH, or run scripts/release (it installs ziglang)")
    raise AssertionError


def fmi_sys_dir() -> Path:
    """fmi-sys's source directory, from cargo metadata of the FMU's build (the version it uses)."""
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--manifest-path", str(ROOT / "packaging/cdylib/Cargo.toml")],
        capture_output=True, text=True, check=True,
    ).stdout
    for package in json.loads(out)["packages"]:
        if package["name"] == "fmi-sys":
            return Path(package["manifest_path"]).parent
    fail("fmi-sys is not a dependency of packaging/cdylib")
    raise AssertionError


def ast(zig: list[str], target: str, include: Path, header: str, tmp: Path) -> dict:
    source = tmp / "ast.c"
    source.write_text(f'#include "{header}"\n')
    # zig cc has no -fsyntax-only that works (it still renames an object): compile to a
    # scratch object and read the AST clang prints on the way
    result = subprocess.run(
        [*zig, "cc", "-target", target, "-I", str(include), "-Xclang", "-ast-dump=json", "-c", "-o", str(tmp / "ast.o"), str(source)],
        capture_output=True, text=True,
    )
    if not result.stdout.startswith("{"):
        fail(f"clang's AST of {header} for {target}: {result.stderr.strip()[:2000]}")
    return json.loads(result.stdout)


def declarations(tree: dict) -> dict:
    """The FMI declarations of one AST: typedefs (name -> (type text, desugared, record fields or
    None)), enum constants (name), function declarations (name -> type text)."""
    records = {}
    for node in tree["inner"]:
        if node["kind"] == "RecordDecl":
            records[node["id"]] = [f["name"] for f in node.get("inner", []) if f["kind"] == "FieldDecl" and f.get("name")]
    typedefs, constants, functions = {}, [], {}

    def owned_record(node: dict) -> str | None:
        stack = list(node.get("inner", []))
        while stack:
            n = stack.pop()
            for key in ("ownedTagDecl", "decl"):
                if isinstance(n.get(key), dict) and n[key].get("id") in records:
                    return n[key]["id"]
            stack.extend(n.get("inner", []))
        return None

    for node in tree["inner"]:
        name = node.get("name", "")
        if node["kind"] == "EnumDecl":
            constants += [c["name"] for c in node.get("inner", []) if c["kind"] == "EnumConstantDecl" and c["name"].startswith("fmi")]
        if not name.startswith(("fmi2", "fmi3")):
            continue
        if node["kind"] == "TypedefDecl":
            t = node["type"]
            record = owned_record(node) if t["qualType"].startswith("struct") else None
            typedefs[name] = (t["qualType"], t.get("desugaredQualType", t["qualType"]), records.get(record))
        elif node["kind"] == "FunctionDecl":
            functions[name] = node["type"]["qualType"]
    return {"typedefs": typedefs, "constants": constants, "functions": functions}


def is_function_type(text: str) -> bool:
    """A function type (not a pointer to one): `fmi2Status (fmi2Component, ...)`."""
    return "(" in text and "(*)" not in text


def probes(decls: dict) -> list[tuple[str, str, bool]]:
    """(label, C expression, counted) of every number to compare; `counted` is False for the
    signedness of plain char."""
    out = []
    for name, (text, desugared, fields) in decls["typedefs"].items():
        if is_function_type(text):
            continue
        out.append((f"sizeof({name})", f"sizeof({name})", True))
        out.append((f"alignof({name})", f"_Alignof({name})", True))
        if desugared in INTEGERS or desugared.startswith("enum ") or text.startswith("enum "):
            out.append((f"signed({name})", f"(({name})-1 < ({name})0)", desugared != "char"))
        for field in fields or []:
            out.append((f"offsetof({name}, {field})", f"offsetof({name}, {field})", True))
            out.append((f"sizeof({name}.{field})", f"sizeof((({name} *)0)->{field})", True))
    for constant in decls["constants"]:
        out.append((constant, f"(long long)({constant})", True))
    return out


def measure(header: str, include: Path, checks: list[tuple[str, str, bool]], tmp: Path) -> dict[str, int]:
    """The values on this machine (x86_64 Linux), by a probe compiled with cc and run."""
    lines = [f'#include "{header}"', "#include <stddef.h>", "#include <stdio.h>", "int main(void) {"]
    for label, expression, _ in checks:
        lines.append(f'    printf("%s\\t%lld\\n", "{label}", (long long)({expression}));')
    lines += ["    return 0;", "}"]
    source = tmp / "probe.c"
    source.write_text("\n".join(lines) + "\n")
    exe = tmp / "probe"
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-I", str(include), "-o", str(exe), str(source)], check=True)
    values = {}
    for line in subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines():
        label, value = line.split("\t")
        values[label] = int(value)
    return values


def assert_file(header: str, checks: list[tuple[str, str, bool]], values: dict[str, int], lie: bool = False) -> str:
    lines = [f'#include "{header}"', "#include <stddef.h>"]
    for i, (label, expression, _) in enumerate(checks):
        expected = values[label] + (1 if lie and i == 0 else 0)
        lines.append(f'_Static_assert(({expression}) == {expected}, "{label} = {expected}");')
    return "\n".join(lines) + "\n"


def compile_asserts(zig: list[str], target: str, include: Path, text: str, tmp: Path) -> list[str]:
    """The labels whose assertion fails for `target` ([] when it compiles)."""
    source = tmp / f"asserts-{target}.c"
    source.write_text(text)
    result = subprocess.run(
        [*zig, "cc", "-target", target, "-I", str(include), "-fno-color-diagnostics", "-c", "-o", str(tmp / "asserts.o"), str(source)],
        capture_output=True, text=True,
    )
    if result.returncode == 0:
        return []
    # clang: "error: static assertion failed [due to requirement '...']: MESSAGE"
    failed = [m.group(1) for m in re.finditer(r"static assertion failed.*?: ([^:\n]+ = -?\d+)$", result.stderr, re.M)]
    return failed or [f"(compile error: {result.stderr.strip()[:1000]})"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--zig", help='the zig command (default: target/release-venv\'s "python -m ziglang", or zig)')
    parser.add_argument("--headers", type=Path, help="fmi-sys's source directory (default: from cargo metadata)")
    args = parser.parse_args()
    zig = zig_command(args.zig)
    base = args.headers or fmi_sys_dir()
    problems = 0
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        for header, folder in HEADERS:
            include = base / folder
            reference = declarations(ast(zig, REFERENCE, include, header, tmp))
            if not reference["typedefs"]:
                fail(f"no fmi typedefs found in {header}")
            checks = probes(reference)
            values = measure(header, include, checks, tmp)
            counted = {label for label, _, c in checks if c}
            print(f"{header}: {len(reference['typedefs'])} typedefs, {len(reference['functions'])} functions, "
                  f"{len(checks)} numbers (measured on {REFERENCE})")
            for target in TARGETS:
                other = declarations(ast(zig, target, include, header, tmp))
                texts = [
                    f"typedef {name}: {reference['typedefs'].get(name, (None,))[0]!r} here, {other['typedefs'].get(name, (None,))[0]!r} there"
                    for name in sorted(set(reference["typedefs"]) | set(other["typedefs"]))
                    if reference["typedefs"].get(name, (None,))[0] != other["typedefs"].get(name, (None,))[0]
                ] + [
                    f"function {name}: {reference['functions'].get(name)!r} here, {other['functions'].get(name)!r} there"
                    for name in sorted(set(reference["functions"]) | set(other["functions"]))
                    if reference["functions"].get(name) != other["functions"].get(name)
                ]
                failed = compile_asserts(zig, target, include, assert_file(header, checks, values), tmp)
                real = [f for f in failed if f.split(" = ")[0] in counted or f.startswith("(")]
                char_only = [f for f in failed if f not in real]
                for line in texts + real:
                    print(f"  {target}: DIFFERS: {line}")
                for line in char_only:
                    print(f"  {target}: plain char differs (c_char in the bindings, resolved per target): {line}")
                problems += len(texts) + len(real)
                # a false assertion must be caught, or the comparison above proves nothing
                lied = compile_asserts(zig, target, include, assert_file(header, checks, values, lie=True), tmp)
                if checks[0][0] not in [f.split(" = ")[0] for f in lied]:
                    print(f"  {target}: the deliberately false assertion on {checks[0][0]} was not reported")
                    problems += 1
                if not texts and not real:
                    print(f"  {target}: agrees with {REFERENCE}{' but for plain char' if char_only else ''} "
                          f"({len(checks)} numbers, {len(reference['typedefs'])} typedef and "
                          f"{len(reference['functions'])} function types)")
    if problems:
        print(f"fmi_layouts: {problems} difference(s)", file=sys.stderr)
        return 1
    print("fmi_layouts: the FMI types are the same on every target checked")
    return 0


if __name__ == "__main__":
    sys.exit(main())
