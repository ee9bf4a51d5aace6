#!/usr/bin/env python3
"""Builds MRDamper.fmu (FMI 2.0 Co-Simulation) in one command.

    python3 packaging/build_fmu.py [--target TRIPLE] [--add-binary PLATFORM=PATH ...]
                                   [--output PATH] [--no-build]

Builds the cdylib of ``packaging/cdylib`` (the main package's FMI exports, linked with fat LTO;
``cargo build --release --manifest-path packaging/cdylib/Cargo.toml``, for ``--target TRIPLE`` if
given) into the main package's target directory, then writes
``<cargo target dir>/fmu/MRDamper.fmu`` (a zip) with

    modelDescription.xml                  (modelDescription/modelDescription.xml, verbatim)
    binaries/<platform>/MRDamper.<ext>    (that cdylib, debug sections stripped; linux64, win64,
                                           darwin64, linux32, ...)
    documentation/index.html              (packaging/documentation.html.in, with the variable
                                           tables generated from modelDescription.xml)

``--add-binary PLATFORM=PATH`` adds a binary built elsewhere (e.g. ``win64=mrdamper_fmu.dll``) so that
one FMU carries several platforms. Prints the path of the FMU. Python standard library only.
"""

from __future__ import annotations

import argparse
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODEL_DESCRIPTION = ROOT / "modelDescription" / "modelDescription.xml"
TEMPLATE = ROOT / "packaging" / "documentation.html.in"

# FMI 2.0 platform folder -> shared-library extension
PLATFORMS = {
    "win32": ".dll",
    "win64": ".dll",
    "linux32": ".so",
    "linux64": ".so",
    "darwin32": ".dylib",
    "darwin64": ".dylib",
}

# Fixed timestamp: the same inputs give the same archive.
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def fail(message: str) -> None:
    print(f"build_fmu.py: error: {message}", file=sys.stderr)
    sys.exit(1)


def platform_of(triple: str) -> tuple[str, str, str]:
    """(FMI 2.0 platform folder, cargo artifact name, extension) for a Rust target triple."""
    arch = triple.split("-", 1)[0]
    bits64 = arch in ("x86_64", "aarch64", "arm64", "powerpc64", "powerpc64le", "riscv64gc", "s390x")
    bits32 = arch in ("i386", "i586", "i686", "x86", "arm", "armv7")
    if not (bits64 or bits32):
        fail(f"unknown architecture {arch!r} in target {triple!r}")
    bits = "64" if bits64 else "32"
    if "windows" in triple:
        return f"win{bits}", "mrdamper_fmu.dll", ".dll"
    if "apple" in triple or "darwin" in triple:
        return f"darwin{bits}", "libmrdamper_fmu.dylib", ".dylib"
    if "linux" in triple:
        # FMI 2.0 predates Linux on aarch64: importers (fmpy, the fmi crate) look in linux64.
        return f"linux{bits}", "libmrdamper_fmu.so", ".so"
    fail(f"no FMI 2.0 platform folder for target {triple!r}")
    raise AssertionError


def host_triple() -> str:
    out = subprocess.run(["rustc", "-vV"], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        if line.startswith("host:"):
            return line.split(":", 1)[1].strip()
    fail("cannot determine the host target from `rustc -vV`")
    raise AssertionError


def target_directory() -> Path:
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return Path(json.loads(out)["target_directory"])


# The FMU's binary is the cdylib of packaging/cdylib (the main package's exports, linked with fat
# LTO, which Cargo does not apply to the main package's own cdylib: its lib is also an rlib).
CDYLIB_MANIFEST = ROOT / "packaging" / "cdylib" / "Cargo.toml"


def cargo_build(target: str | None, target_dir: Path) -> None:
    cmd = [
        "cargo",
        "build",
        "--release",
        "--manifest-path",
        str(CDYLIB_MANIFEST),
        "--target-dir",
        str(target_dir),
    ]
    if target:
        cmd += ["--target", target]
    print("+ " + " ".join(cmd), file=sys.stderr)
    result = subprocess.run(cmd, cwd=ROOT)
    if result.returncode != 0:
        fail(f"cargo build failed (exit {result.returncode})")


# ---- documentation ------------------------------------------------------------------------


def fmt_number(text: str | None) -> str:
    return "" if text is None else html.escape(text)


def variable_rows(root: ET.Element, causality: str) -> list[dict]:
    rows = []
    for sv in root.find("ModelVariables"):
        if sv.get("causality", "local") != causality:
            continue
        typ = next(iter(sv))
        rows.append(
            {
                "name": sv.get("name"),
                "vr": sv.get("valueReference"),
                "type": typ.tag,
                "variability": sv.get("variability", "continuous"),
                "unit": typ.get("unit", ""),
                "display": typ.get("displayUnit", ""),
                "start": typ.get("start"),
                "min": typ.get("min"),
                "max": typ.get("max"),
                "description": sv.get("description", ""),
            }
        )
    return rows


def table(headers: list[str], rows: list[list[str]], numeric: set[int] = frozenset()) -> str:
    out = ["<table>", "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in headers) + "</tr>"]
    for row in rows:
        cells = []
        for i, cell in enumerate(row):
            cls = ' class="num"' if i in numeric else ""
            cells.append(f"<td{cls}>{cell}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def code(text: str) -> str:
    return f"<code>{html.escape(text)}</code>" if text else ""


def documentation(root: ET.Element, platforms: list[str]) -> str:
    cs = root.find("CoSimulation")
    inputs = variable_rows(root, "input")
    outputs = variable_rows(root, "output")
    parameters = variable_rows(root, "parameter")

    def unit(r: dict) -> str:
        u = html.escape(r["unit"])
        return f"{u} (display {html.escape(r['display'])})" if r["display"] else u

    def rng(r: dict) -> str:
        lo, hi = r["min"], r["max"]
        if lo is None and hi is None:
            return ""
        return f"[{fmt_number(lo) or '−∞'}, {fmt_number(hi) or '∞'}]"

    tables = {
        "@INPUTS@": table(
            ["name", "vr", "unit", "start", "description"],
            [[code(r["name"]), r["vr"], unit(r), fmt_number(r["start"]), html.escape(r["description"])] for r in inputs],
            {1, 3},
        ),
        "@OUTPUTS@": table(
            ["name", "vr", "unit", "description"],
            [[code(r["name"]), r["vr"], unit(r), html.escape(r["description"])] for r in outputs],
            {1},
        ),
        "@PARAMETERS@": table(
            ["name", "type", "vr", "variability", "start", "unit", "declared range", "description"],
            [
                [
                    code(r["name"]),
                    r["type"],
                    r["vr"],
                    r["variability"],
                    fmt_number(r["start"]),
                    unit(r),
                    rng(r),
                    html.escape(r["description"]),
                ]
                for r in parameters
            ],
            {2, 4},
        ),
        "@CAPABILITIES@": table(
            ["attribute", "value"],
            [[code(k), code(v)] for k, v in cs.attrib.items()],
        ),
        "@LOG_CATEGORIES@": table(
            ["category", "description"],
            [[code(c.get("name", "")), html.escape(c.get("description", ""))] for c in root.find("LogCategories")],
        ),
    }
    text = TEMPLATE.read_text(encoding="utf-8")
    scalars = {
        "@MODEL_NAME@": root.get("modelName", ""),
        "@MODEL_IDENTIFIER@": cs.get("modelIdentifier", ""),
        "@DESCRIPTION@": root.get("description", ""),
        "@VERSION@": root.get("version", ""),
        "@GUID@": root.get("guid", ""),
        "@GENERATION_TOOL@": root.get("generationTool", ""),
        "@PLATFORMS@": ", ".join(platforms),
    }
    for key, value in scalars.items():
        text = text.replace(key, html.escape(value))
    for key, value in tables.items():
        text = text.replace(key, value)
    left = re.findall(r"@[A-Z][A-Z_]*@", text)
    if left:
        fail(f"documentation template: unknown placeholder(s) {sorted(set(left))}")
    return text


# ---- archive ------------------------------------------------------------------------------


def add_file(zf: zipfile.ZipFile, arcname: str, data: bytes, executable: bool = False) -> None:
    info = zipfile.ZipInfo(arcname, date_time=ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = ((0o755 if executable else 0o644) | 0o100000) << 16
    zf.writestr(info, data)


def binary_bytes(path: Path, strip: bool) -> bytes:
    """The binary as packaged: with `strip`, an ELF binary loses its debug sections (the
    line tables the release profile keeps for profiling: about 5 MB of 5.3); its symbols,
    the fmi2* exports among them, stay."""
    data = path.read_bytes()
    tool = shutil.which("strip")
    if not (strip and data[:4] == b"\x7fELF" and tool):
        return data
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / path.name
        result = subprocess.run([tool, "--strip-debug", "-o", str(out), str(path)], capture_output=True, text=True)
        if result.returncode != 0:
            fail(f"strip failed on {path}: {result.stderr.strip()}")
        return out.read_bytes()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--target", help="Rust target triple to build for (default: the host)")
    parser.add_argument(
        "--add-binary",
        action="append",
        default=[],
        metavar="PLATFORM=PATH",
        help="add a binary built elsewhere, e.g. win64=path/to/mrdamper_fmu.dll (repeatable)",
    )
    parser.add_argument("--output", type=Path, help="FMU path (default: <target dir>/fmu/MRDamper.fmu)")
    parser.add_argument("--no-build", action="store_true", help="package the existing build, do not run cargo")
    parser.add_argument(
        "--keep-debug",
        action="store_true",
        help="package the binary as built, with its line tables (default: debug sections stripped)",
    )
    args = parser.parse_args()

    root = ET.parse(MODEL_DESCRIPTION).getroot()
    model_identifier = root.find("CoSimulation").get("modelIdentifier")

    triple = args.target or host_triple()
    platform, artifact, ext = platform_of(triple)
    target_dir = target_directory()
    if not args.no_build:
        cargo_build(args.target, target_dir)
    build_dir = target_dir / args.target / "release" if args.target else target_dir / "release"
    binaries: dict[str, Path] = {platform: build_dir / artifact}

    for spec in args.add_binary:
        name, sep, path = spec.partition("=")
        if not sep or name not in PLATFORMS:
            fail(f"--add-binary {spec!r}: expected PLATFORM=PATH with PLATFORM one of {', '.join(PLATFORMS)}")
        if not Path(path).suffix == PLATFORMS[name]:
            fail(f"--add-binary {spec!r}: a {name} binary must end in {PLATFORMS[name]}")
        if name in binaries:
            fail(f"--add-binary {spec!r}: platform {name} given twice")
        binaries[name] = Path(path)
    for name, path in binaries.items():
        if not path.is_file():
            fail(f"binary for {name} not found: {path}")

    output = args.output or target_dir / "fmu" / f"{model_identifier}.fmu"
    output.parent.mkdir(parents=True, exist_ok=True)
    tmp = output.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w") as zf:
        add_file(zf, "modelDescription.xml", MODEL_DESCRIPTION.read_bytes())
        for name in sorted(binaries):
            add_file(
                zf,
                f"binaries/{name}/{model_identifier}{PLATFORMS[name]}",
                binary_bytes(binaries[name], strip=not args.keep_debug),
                executable=True,
            )
        add_file(zf, "documentation/index.html", documentation(root, sorted(binaries)).encode("utf-8"))
    os.replace(tmp, output)
    print(output)


if __name__ == "__main__":
    main()
