#!/usr/bin/env python3
"""Builds MRDamper.fmu (FMI 2.0 Co-Simulation) and MRDamper-fmi3.fmu (FMI 3.0 Co-Simulation) in
one command, from one binary.

    python3 packaging/build_fmu.py [--target TRIPLE] [--add-binary PLATFORM=PATH ...]
                                   [--output PATH] [--output-fmi3 PATH] [--no-build]
    python3 packaging/build_fmu.py --platforms linux,windows,macos [--cross-target-dir DIR]

Builds the cdylib of ``packaging/cdylib`` (the main package's FMI exports, linked with fat LTO;
``cargo build --release --manifest-path packaging/cdylib/Cargo.toml``, for ``--target TRIPLE`` if
given) into the main package's target directory, then writes
``<cargo target dir>/fmu/MRDamper.fmu`` (a zip) with

    modelDescription.xml                  (modelDescription/modelDescription.xml, verbatim)
    binaries/<platform>/MRDamper.<ext>    (that cdylib, debug sections stripped; linux64, win64,
                                           darwin64, linux32, ...)
    documentation/index.html              (packaging/documentation.html.in, with the variable
                                           tables generated from modelDescription.xml)

and ``<cargo target dir>/fmu/MRDamper-fmi3.fmu`` with the same binary and documentation for FMI 3.0:

    modelDescription.xml                  (modelDescription/fmi3/modelDescription.xml, verbatim:
                                           build.rs generates it from the FMI 2.0 one and fails
                                           the build while the committed copy is stale)
    binaries/<arch>-<sys>/MRDamper.<ext>  (FMI 3.0 platform tuples: x86_64-linux, x86_64-windows,
                                           x86_64-darwin, aarch64-darwin, ...)
    documentation/index.html

The binary exports the fmi2* and the fmi3* functions; each FMU's model description names the
ones its importer calls. The FMI 3.0 platform tuple of a binary is read from its header (ELF, PE
or Mach-O; a universal macOS binary goes into the folder of each of its architectures), the
operating system from its FMI 2.0 platform.

``--add-binary PLATFORM=PATH`` adds a binary built elsewhere (e.g. ``win64=mrdamper_fmu.dll``) to
both FMUs, under its FMI 2.0 platform folder in one and its FMI 3.0 platform tuple in the other, so
that one FMU carries several platforms. Prints the paths of the two FMUs, FMI 2.0 first. Python
standard library only.

``--platforms linux,windows,macos`` (what scripts/release runs, which first installs the tools)
builds every binary on this Linux machine into ``<cargo target dir>/cross``: Linux with the
toolchain on PATH, Windows (x86_64-pc-windows-gnu, MinGW-w64) and macOS (x86_64 and aarch64, linked
by zig through cargo-zigbuild, joined by llvm-lipo into one universal binary for darwin64; the
FMI 3.0 FMU gets each architecture's own) with Debian's Rust and -Zbuild-std. Those builds keep no
path of this machine (--remap-path-prefix, no debug info), and each binary is checked before it is
packaged: exactly the FMI functions of src/fmi/names.rs exported, only system libraries loaded,
the expected machine, none of the C library's platform-dependent math functions imported (the
model's come from src/model/math.rs: the same bits on every platform), no build path in it, on
macOS the install name; a failed check fails the build. The documentation's platform list then
says for each binary what it needs and how far it is tested. Without --platforms nothing of this runs: the default build is the host's, as above.

The documentation template holds both versions' text: ``<!--fmi2-->...<!--/fmi2-->`` and
``<!--fmi3-->...<!--/fmi3-->`` are kept for their version only (the markers removed), and
``@FMI@`` is the function prefix (``fmi2``, ``fmi3``).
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
# Generated from MODEL_DESCRIPTION by build.rs, which fails the build while this copy is stale.
MODEL_DESCRIPTION_FMI3 = ROOT / "modelDescription" / "fmi3" / "modelDescription.xml"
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

# FMI 2.0 platform folder -> FMI 3.0 operating system, and the FMI 3.0 platform tuple of the
# standard's table ("Platform Tuple Examples") for a binary whose header names no architecture.
FMI3_SYSTEMS = {"win": "windows", "linux": "linux", "darwin": "darwin"}
FMI3_TUPLE_OF_FMI2 = {
    "win32": "x86-windows",
    "win64": "x86_64-windows",
    "linux32": "x86-linux",
    "linux64": "x86_64-linux",
    "darwin32": "x86-darwin",
    "darwin64": "x86_64-darwin",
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


# FMI 3.0 architecture names by machine code: ELF e_machine, PE Machine, Mach-O cputype.
ELF_ARCHITECTURES = {3: "x86", 62: "x86_64", 40: "aarch32", 183: "aarch64"}
PE_ARCHITECTURES = {0x14C: "x86", 0x8664: "x86_64", 0x1C0: "aarch32", 0x1C4: "aarch32", 0xAA64: "aarch64"}
MACHO_ARCHITECTURES = {7: "x86", 0x01000007: "x86_64", 12: "aarch32", 0x0100000C: "aarch64"}


def architectures(data: bytes) -> list[str]:
    """The FMI 3.0 architectures of a shared library (several for a universal Mach-O binary),
    from its header; [] if it is none of ELF, PE and Mach-O or names an unknown machine."""
    u16 = lambda off, order="little": int.from_bytes(data[off : off + 2], order)  # noqa: E731
    u32 = lambda off, order="little": int.from_bytes(data[off : off + 4], order)  # noqa: E731
    found: list[int] = []
    if data[:4] == b"\x7fELF" and len(data) >= 20:
        order = "big" if data[5] == 2 else "little"
        return [a for a in [ELF_ARCHITECTURES.get(u16(18, order))] if a]
    if data[:2] == b"MZ" and len(data) >= 0x40:
        pe = u32(0x3C)
        if data[pe : pe + 4] == b"PE\0\0":
            return [a for a in [PE_ARCHITECTURES.get(u16(pe + 4))] if a]
        return []
    if data[:4] in (b"\xce\xfa\xed\xfe", b"\xcf\xfa\xed\xfe"):  # thin Mach-O, little-endian
        found = [u32(4)]
    elif data[:4] in (b"\xca\xfe\xba\xbe", b"\xca\xfe\xba\xbf"):  # universal (fat, fat64)
        entry = 20 if data[3] == 0xBE else 32
        count = u32(4, "big")
        found = [u32(8 + i * entry, "big") for i in range(min(count, 16))]
    names = [MACHO_ARCHITECTURES.get(c) for c in found]
    return sorted(set(n for n in names if n)) if names and all(names) else []


def fmi3_tuples(platform: str, data: bytes, path: Path) -> list[str]:
    """The FMI 3.0 platform tuples (binaries/ folders) of the binary `data` of FMI 2.0 platform
    `platform`: its architectures and the platform's operating system."""
    system = FMI3_SYSTEMS[re.sub(r"\d+$", "", platform)]
    archs = architectures(data)
    if not archs:
        tuple_ = FMI3_TUPLE_OF_FMI2[platform]
        print(
            f"build_fmu.py: warning: cannot read the architecture of {path}: packaged as {tuple_} for FMI 3.0",
            file=sys.stderr,
        )
        return [tuple_]
    bits = "64" if platform.endswith("64") else "32"
    if any(("64" in a) != (bits == "64") for a in archs):
        print(
            f"build_fmu.py: warning: {path} is {', '.join(archs)}, but given for {platform}",
            file=sys.stderr,
        )
    return [f"{a}-{system}" for a in archs]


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


# ---- several platforms from this machine (--platforms) -------------------------------------
#
# The release FMUs carry Linux, Windows and macOS binaries, all cross-built here: Windows with
# MinGW-w64, macOS with zig as the linker (cargo-zigbuild), both with Debian's Rust (rustc-web),
# whose standard library sources let cargo build std for a target rustup has no std for here
# (-Zbuild-std; RUSTC_BOOTSTRAP=1 unlocks it on a stable compiler). scripts/release installs all
# of it. Every binary is checked before it is packaged (check_binary); the default, Linux-only
# build above is not touched by any of this.

RELEASE_PLATFORMS = ("linux", "windows", "macos")
WINDOWS_TRIPLE = "x86_64-pc-windows-gnu"
MACOS_TRIPLES = ("x86_64-apple-darwin", "aarch64-apple-darwin")
# The macOS binary's install name (LC_ID_DYLIB): without one, the linker writes the build's
# output path into the binary. Importers load it by path; @rpath/ is the usual neutral prefix.
MACOS_INSTALL_NAME = "@rpath/{model_identifier}.dylib"
# The oldest macOS each architecture's binary loads on: Rust's minimum for the target, which its
# objects are compiled for (the linker is told so by packaging/cdylib/macho-link).
MACOS_MINIMUM = {"x86_64": "10.12", "aarch64": "11.0"}
# Defined by the linker, not the code: zig's linker exports them from every dylib (Apple's does
# not); nothing looks them up by name.
MACOS_LINKER_EXPORTS = {"_mh_dylib_header", "__dso_handle"}

# What the binaries may load, by platform (names compared case-insensitively on Windows).
# Windows: the system DLLs Rust's std and MinGW's runtime use (api-ms-win-* are the API sets of
# Windows 7 and later; bcryptprimitives' ProcessPrng needs Windows 10); never MinGW's own DLLs
# (libgcc_s_seh-1.dll, libwinpthread-1.dll), which a Windows machine does not have.
ALLOWED_DLLS = {
    "kernel32.dll", "ntdll.dll", "msvcrt.dll", "advapi32.dll", "bcryptprimitives.dll",
    "ws2_32.dll", "userenv.dll",
}
ALLOWED_DLL_PREFIXES = ("api-ms-win-core-",)
# Linux: glibc and the unwinder every distribution has.
ALLOWED_SONAMES = {
    "libc.so.6", "libm.so.6", "libgcc_s.so.1", "ld-linux-x86-64.so.2", "libdl.so.2",
    "libpthread.so.0", "librt.so.1",
}
ALLOWED_DYLIBS = {"/usr/lib/libSystem.B.dylib"}

NAMES_RS = ROOT / "src" / "fmi" / "names.rs"


def fmi_exports() -> list[str]:
    """The functions the binary must export, exactly: FMI2_FUNCTIONS and FMI3_FUNCTIONS of
    src/fmi/names.rs (the list build.rs turns into the linkers' export lists)."""
    text = NAMES_RS.read_text(encoding="utf-8")
    names: list[str] = []
    for const in ("FMI2_FUNCTIONS", "FMI3_FUNCTIONS"):
        m = re.search(rf"pub const {const}: \[&str; (\d+)\] = \[(.*?)\];", text, re.DOTALL)
        if not m:
            fail(f"{NAMES_RS}: no {const}")
        found = re.findall(r'"([A-Za-z0-9_]+)"', m.group(2))
        if len(found) != int(m.group(1)):
            fail(f"{NAMES_RS}: {const} declares {m.group(1)} names and lists {len(found)}")
        names += found
    return names


def tool(*names: str, hint: str) -> str:
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    fail(f"{names[0]} not found ({hint}; scripts/release installs it)")
    raise AssertionError


def run_tool(cmd: list[str]) -> str:
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        fail(f"{' '.join(cmd)} failed: {result.stderr.strip()[:2000]}")
    return result.stdout


def exported_names(platform: str, path: Path) -> list[str]:
    """The exported function names, from the binary's own tables (Mach-O: without the leading
    underscore of C symbols)."""
    if platform.startswith("win"):
        out = run_tool([tool("llvm-readobj-14", "llvm-readobj", hint="apt llvm-14"), "--coff-exports", str(path)])
        return re.findall(r"^\s*Name: (\S+)$", out, re.M)
    if platform.startswith("darwin"):
        out = run_tool([tool("llvm-objdump-14", "llvm-objdump", hint="apt llvm-14"), "--macho", "--arch=all", "--exports-trie", str(path)])
        return [m[1:] if m.startswith("_") else m for m in re.findall(r"^0x[0-9A-Fa-f]+\s+(\S+)", out, re.M)]
    out = run_tool([tool("llvm-nm-14", "llvm-nm", "nm", hint="apt llvm-14"), "-D", "--defined-only", str(path)])
    return [line.split()[-1] for line in out.splitlines() if line.strip()]


def dependencies(platform: str, path: Path) -> list[str]:
    """The libraries the binary loads: imported DLLs, DT_NEEDED entries, LC_LOAD_DYLIB paths."""
    if platform.startswith("win"):
        out = run_tool([tool("llvm-readobj-14", "llvm-readobj", hint="apt llvm-14"), "--coff-imports", str(path)])
        return sorted(set(re.findall(r"^\s*Name: (\S+\.dll)$", out, re.M | re.I)), key=str.lower)
    if platform.startswith("darwin"):
        out = run_tool([tool("llvm-objdump-14", "llvm-objdump", hint="apt llvm-14"), "--macho", "--arch=all", "--dylibs-used", str(path)])
        # a "<file> (architecture ...):" line per slice, then "\t<path> (compatibility version ...)"
        # a library; the binary's own install name (LC_ID_DYLIB) among them
        own = macho_install_name(path)
        libs = [line.strip().split(" (compatibility")[0] for line in out.splitlines() if line.startswith("\t")]
        return sorted(set(lib for lib in libs if lib != own))
    out = run_tool([tool("llvm-readobj-14", "llvm-readobj", hint="apt llvm-14"), "--needed-libs", str(path)])
    m = re.search(r"NeededLibraries \[(.*?)\]", out, re.DOTALL)
    return [line.strip() for line in (m.group(1) if m else "").splitlines() if line.strip()]


def imported_names(platform: str, path: Path) -> list[str]:
    """The function names the binary takes from other libraries (Mach-O: without the leading
    underscore of C symbols; ELF: without the symbol version)."""
    if platform.startswith("win"):
        out = run_tool([tool("llvm-readobj-14", "llvm-readobj", hint="apt llvm-14"), "--coff-imports", str(path)])
        return sorted(set(re.findall(r"^\s*Symbol: (\S+)", out, re.M)))
    if platform.startswith("darwin"):
        out = run_tool([tool("llvm-nm-14", "llvm-nm", hint="apt llvm-14"), "--undefined-only", "--arch=all", str(path)])
        names = [line.split()[-1] for line in out.splitlines() if line.strip() and not line.endswith(":")]
        return sorted(set(n[1:] if n.startswith("_") else n for n in names))
    out = run_tool([tool("llvm-nm-14", "llvm-nm", "nm", hint="apt llvm-14"), "-D", "--undefined-only", str(path)])
    return sorted(set(line.split()[-1].split("@")[0] for line in out.splitlines() if line.strip()))


# The C library's functions whose results are not defined to the bit (every libm rounds them its
# own way: MinGW's expm1 is one ulp off glibc's in 5-13 % of the FMU's calls). The model takes
# them from Rust (src/model/math.rs), so that every platform gives the same bits; an import of
# one of them would undo that. The functions of EXACT_MATH are defined to the bit: allowed.
PLATFORM_DEPENDENT_MATH = {
    f"{name}{suffix}"
    for name in ("exp", "exp2", "exp10", "expm1", "log", "log2", "log10", "log1p", "pow", "cbrt", "hypot",
                 "sin", "cos", "tan", "sincos", "asin", "acos", "atan", "atan2",
                 "sinh", "cosh", "tanh", "asinh", "acosh", "atanh", "erf", "erfc", "lgamma", "tgamma")
    for suffix in ("", "f", "l")
}
# The C library's math functions whose results IEEE 754 defines exactly (the same on every platform).
EXACT_MATH = {
    f"{name}{suffix}"
    for name in ("sqrt", "fma", "floor", "ceil", "trunc", "round", "rint", "nearbyint", "fabs", "fmod",
                 "copysign", "ldexp", "frexp", "scalbn", "modf", "fmin", "fmax")
    for suffix in ("", "f", "l")
}


def disallowed(platform: str, libs: list[str]) -> list[str]:
    if platform.startswith("win"):
        return [d for d in libs if d.lower() not in ALLOWED_DLLS and not d.lower().startswith(ALLOWED_DLL_PREFIXES)]
    if platform.startswith("darwin"):
        return [d for d in libs if d not in ALLOWED_DYLIBS]
    return [d for d in libs if d not in ALLOWED_SONAMES]


def build_paths() -> list[str]:
    """Paths of this machine that must not be left in a released binary (panic locations,
    debug info, install names all carry them unless remapped): this checkout (and the one the
    snapshot was taken from), the home and cargo directories, and the usual roots of build
    machines."""
    paths = {str(ROOT) + "/", "/work/", "/root/", "/home/"}
    if os.environ.get(SNAPSHOT_OF):
        paths.add(os.environ[SNAPSHOT_OF].rstrip("/") + "/")
    for var in ("HOME", "CARGO_HOME"):
        value = os.environ.get(var, "")
        if len(value) > 1:
            paths.add(value.rstrip("/") + "/")
    return sorted(paths)


def leaked_paths(data: bytes, paths: list[str]) -> list[str]:
    """The strings of `data` (runs of printable bytes, as strings(1) reads them) holding one of
    `paths`, each once, in the order they occur (all of them: a caller that shows a few must
    not hide the rest from a caller that checks for one)."""
    hits = {}
    for m in re.finditer(rb"[\x20-\x7e]{4,}", data):
        s = m.group().decode("ascii")
        if any(p in s for p in paths):
            hits.setdefault(s[:160], None)
    return list(hits)


def macho_install_name(path: Path) -> str:
    out = run_tool([tool("llvm-objdump-14", "llvm-objdump", hint="apt llvm-14"), "--macho", "--arch=all", "--dylib-id", str(path)])
    names = {line.strip() for line in out.splitlines() if line.strip() and not line.rstrip().endswith(":")}
    return names.pop() if len(names) == 1 else " | ".join(sorted(names))


def macho_minimum_os(path: Path) -> str:
    """The minimum macOS version of a Mach-O binary (LC_BUILD_VERSION minos; of each slice of a
    universal one, joined by /)."""
    out = run_tool([tool("llvm-objdump-14", "llvm-objdump", hint="apt llvm-14"), "--macho", "--arch=all", "--private-headers", str(path)])
    # LC_BUILD_VERSION's minos, or LC_VERSION_MIN_MACOSX's version (written for versions before
    # 10.14), slice by slice
    found = [a or b for a, b in re.findall(
        r"cmd LC_BUILD_VERSION\n(?:[^\n]*\n){0,4}?\s*minos (\S+)|cmd LC_VERSION_MIN_MACOSX\n(?:[^\n]*\n){0,2}?\s*version (\S+)", out)]
    return "/".join(dict.fromkeys(found)) or "?"


def glibc_needed(data: bytes) -> str:
    """The newest GLIBC_x.y symbol version the binary asks for (its minimum glibc)."""
    versions = {tuple(int(p) for p in v.split(b".")) for v in re.findall(rb"GLIBC_(\d+\.\d+(?:\.\d+)?)\x00", data)}
    return "GLIBC_" + ".".join(map(str, max(versions))) if versions else "?"


def check_binary(
    platform: str, data: bytes, expected_archs: list[str], model_identifier: str
) -> tuple[list[str], str, str]:
    """Checks one binary as it is packaged (FMI 2.0 platform `platform`): (problems, summary,
    the minimum system version it needs, for the documentation).
    It must export exactly the FMI functions of src/fmi/names.rs, load only the platform's system
    libraries, import none of PLATFORM_DEPENDENT_MATH, be built for `expected_archs` and hold no
    path of this machine; a macOS binary also has the install name MACOS_INSTALL_NAME."""
    problems: list[str] = []
    archs = architectures(data)
    if archs != sorted(expected_archs):
        problems.append(f"built for {archs or 'an unknown machine'}, expected {sorted(expected_archs)}")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{model_identifier}{PLATFORMS[platform]}"
        path.write_bytes(data)
        expected = fmi_exports()
        exports = exported_names(platform, path)
        if platform.startswith("darwin"):
            if len(archs) > 1:
                exports = sorted(set(exports))  # llvm-objdump lists a universal binary's slices in turn
            exports = [e for e in exports if e not in MACOS_LINKER_EXPORTS]
        extra = sorted(set(exports) - set(expected))
        missing = sorted(set(expected) - set(exports))
        if extra or missing or len(exports) != len(expected):
            problems.append(
                f"exports {len(exports)} names, expected the {len(expected)} FMI functions"
                + (f"; not FMI: {', '.join(extra[:10])}" if extra else "")
                + (f"; missing: {', '.join(missing[:10])}" if missing else "")
            )
        libs = dependencies(platform, path)
        bad = disallowed(platform, libs)
        if bad:
            problems.append(f"loads {', '.join(bad)}, not a system library of {platform}")
        math = sorted(set(imported_names(platform, path)) & PLATFORM_DEPENDENT_MATH)
        if math:
            problems.append(f"imports the C library's {', '.join(math)}: its bits differ between platforms "
                            "(take it from src/model/math.rs)")
        leaks = leaked_paths(data, build_paths())
        if leaks:
            more = f" (and {len(leaks) - 5} more)" if len(leaks) > 5 else ""
            problems.append(f"holds {len(leaks)} build path(s): " + " | ".join(leaks[:5]) + more)
        detail = ""
        if platform.startswith("darwin"):
            want = MACOS_INSTALL_NAME.format(model_identifier=model_identifier)
            name = macho_install_name(path)
            if name != want:
                problems.append(f"install name {name!r}, expected {want!r}")
            found_os = macho_minimum_os(path)
            want_os = "/".join(dict.fromkeys(MACOS_MINIMUM.get(a, "?") for a in sorted(expected_archs, key=["x86_64", "aarch64"].index)))
            if found_os != want_os:
                problems.append(f"built for macOS {found_os} or later, expected {want_os}")
            detail = f"macOS {found_os} or later"
        elif platform.startswith("linux"):
            detail = f"glibc {glibc_needed(data).removeprefix('GLIBC_')} or later"
    fmi2 = sum(1 for e in exports if e.startswith("fmi2"))
    fmi3 = sum(1 for e in exports if e.startswith("fmi3"))
    summary = (
        f"{'/'.join(archs)}: {len(exports)} exports ({fmi2} fmi2, {fmi3} fmi3, {len(exports) - fmi2 - fmi3} other), "
        f"loads {', '.join(libs) or 'nothing'}" + (f", needs {detail}" if detail else "")
    )
    return problems, summary, detail


def remap_flags(target_dir: Path, rustc: str) -> list[str]:
    """rustc flags that replace this machine's paths in what the binary keeps of its sources
    (panic locations): the checkout, cargo's registry, the target directory, the standard
    library's sources (for -Zbuild-std; as the official builds have them, /rustc/<commit>).
    rustc applies the last prefix that matches, so the longer ones come last."""
    commit = "unknown"
    out = subprocess.run([rustc, "-vV"], capture_output=True, text=True).stdout
    m = re.search(r"^commit-hash: (\S+)", out, re.M)
    if m:
        commit = m.group(1)
    sysroot = subprocess.run([rustc, "--print", "sysroot"], capture_output=True, text=True).stdout.strip()
    pairs: list[tuple[str, str]] = []
    home = os.environ.get("HOME", "")
    if len(home) > 1:
        pairs.append((home, "/home"))
    cargo_home = os.environ.get("CARGO_HOME") or (home and os.path.join(home, ".cargo"))
    if cargo_home:
        pairs.append((cargo_home, "/cargo"))
    if sysroot:
        src = Path(sysroot) / "lib" / "rustlib" / "src" / "rust"
        for p in sorted({str(src), os.path.realpath(src)}):
            pairs.append((p, f"/rustc/{commit}"))
    pairs.append((str(ROOT), "/mrdamper"))
    pairs.append((str(target_dir), "/target"))
    # a prefix inside another (the snapshot inside the target directory) after it
    pairs.sort(key=lambda pair: len(pair[0]))
    return [f"--remap-path-prefix={a}={b}" for a, b in pairs]


def clang_include() -> str:
    """clang's own headers (stddef.h, mm_malloc.h, ...) for bindgen: the libclang that clang-sys
    loads here does not find them by itself for a cross target."""
    given = os.environ.get("MRDAMPER_CLANG_INCLUDE")
    if given:
        return given
    found = sorted(Path("/usr/lib").glob("llvm-*/lib/clang/*/include/stddef.h"))
    if not found:
        fail("clang's include directory not found (apt libclang-dev; or set MRDAMPER_CLANG_INCLUDE)")
    return str(found[-1].parent)


def release_env(target_dir: Path, rustc: str, extra: list[str] = ()) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("RUSTFLAGS", None)  # CARGO_ENCODED_RUSTFLAGS below is the one set of flags
    # with --target given, these reach the target's crates (std too) and not the build scripts
    env["CARGO_ENCODED_RUSTFLAGS"] = "\x1f".join(remap_flags(target_dir, rustc) + list(extra))
    # no debug info: no source paths in it, no DWARF in a DLL that nothing would strip, no
    # object-file paths in a Mach-O debug map (the Linux default build strips its line tables
    # when packaging anyway)
    env["CARGO_PROFILE_RELEASE_DEBUG"] = "false"
    return env


def cross_toolchain() -> tuple[str, str]:
    """Debian's cargo and rustc (rustc-web; the rustup toolchain first on PATH cannot build std for
    another target here)."""
    cargo = os.environ.get("MRDAMPER_CROSS_CARGO", "/usr/bin/cargo")
    rustc = os.environ.get("MRDAMPER_CROSS_RUSTC", "/usr/bin/rustc")
    for p in (cargo, rustc):
        if not os.access(p, os.X_OK):
            fail(f"{p} not found: the cross builds need Debian's Rust with its std sources "
                 "(apt-get install rustc-web cargo-web rust-web-src; scripts/release does it)")
    return cargo, rustc


def run_build(cmd: list[str], env: dict[str, str], what: str) -> None:
    print("+ " + " ".join(cmd), file=sys.stderr)
    result = subprocess.run(cmd, cwd=ROOT, env=env)
    if result.returncode != 0:
        fail(f"the {what} build failed (exit {result.returncode})")


def build_linux(target_dir: Path) -> Path:
    """The Linux binary as the default build makes it (the rustup toolchain on PATH), but with the
    paths remapped and no debug info, in the cross target directory (other flags than the
    default build's: building it in the main target directory would rebuild both in turn)."""
    triple = host_triple()
    if "linux" not in triple:
        fail(f"--platforms linux: this machine is {triple}, not Linux")
    rustc = shutil.which("rustc") or "rustc"
    cmd = ["cargo", "build", "--release", "--manifest-path", str(CDYLIB_MANIFEST), "--target-dir", str(target_dir), "--target", triple]
    run_build(cmd, release_env(target_dir, rustc), "Linux")
    return target_dir / triple / "release" / "libmrdamper_fmu.so"


def build_windows(target_dir: Path) -> Path:
    cargo, rustc = cross_toolchain()
    tool("x86_64-w64-mingw32-gcc", hint="apt gcc-mingw-w64-x86-64")
    env = release_env(target_dir, rustc)
    key = WINDOWS_TRIPLE.upper().replace("-", "_")
    env.update(
        {
            "RUSTC": rustc,
            "RUSTC_BOOTSTRAP": "1",
            # MinGW's gcc without rustc's export list (see the script)
            f"CARGO_TARGET_{key}_LINKER": str(ROOT / "packaging" / "cdylib" / "mingw-link"),
            f"BINDGEN_EXTRA_CLANG_ARGS_{WINDOWS_TRIPLE.replace('-', '_')}": f"-I{clang_include()}",
        }
    )
    cmd = [cargo, "build", "--release", "-Zbuild-std=std,panic_unwind", "--target", WINDOWS_TRIPLE,
           "--manifest-path", str(CDYLIB_MANIFEST), "--target-dir", str(target_dir)]
    run_build(cmd, env, "Windows")
    return target_dir / WINDOWS_TRIPLE / "release" / "mrdamper_fmu.dll"


def zigbuild() -> Path:
    given = os.environ.get("MRDAMPER_CARGO_ZIGBUILD")
    if given:
        return Path(given)
    found = shutil.which("cargo-zigbuild")
    if found:
        return Path(found)
    venv = target_directory() / "release-venv" / "bin" / "cargo-zigbuild"
    if venv.exists():
        return venv
    fail("cargo-zigbuild not found (pip install ziglang cargo-zigbuild; scripts/release does it in target/release-venv)")
    raise AssertionError


def bindgen_stub_include(target_dir: Path) -> Path:
    """A directory with an empty <stdlib.h> for bindgen's view of the FMI headers on macOS.
    fmi2Functions.h and fmi3Functions.h include <stdlib.h>, of which bindgen keeps nothing (its
    allow-list is fmi2*/fmi3*), and there are no Linux C-library headers for the macOS build's
    architecture here; cargo-zigbuild appends zig's macOS headers to bindgen's arguments, whose
    stdlib.h would mix macOS types into the Linux target's. Found first (-I), this one keeps them
    out; stddef.h, stdint.h and stdbool.h, the ones that define the FMI types, are clang's own."""
    stub = target_dir / "bindgen-include"
    stub.mkdir(parents=True, exist_ok=True)
    header = stub / "stdlib.h"
    text = "/* empty: see packaging/build_fmu.py, bindgen_stub_include */\n"
    if not header.is_file() or header.read_text() != text:
        header.write_text(text)
    return stub


def fmi_sys_bindings(target_dir: Path, triple: str) -> dict[str, bytes]:
    """The FMI bindings fmi-sys generated in the last build for `triple` (the newest of its
    build directories)."""
    found: dict[str, bytes] = {}
    for name in ("fmi2_bindings.rs", "fmi3_bindings.rs"):
        files = sorted(
            (target_dir / triple / "release" / "build").glob(f"fmi-sys-*/out/{name}"), key=lambda p: p.stat().st_mtime
        )
        if files:
            found[name] = files[-1].read_bytes()
    return found


def build_macos(target_dir: Path, model_identifier: str) -> tuple[Path, dict[str, Path]]:
    """The universal binary (FMI 2.0 darwin64) and the thin one of each architecture (FMI 3.0
    x86_64-darwin, aarch64-darwin)."""
    cargo, rustc = cross_toolchain()
    zb = zigbuild()
    thin: dict[str, Path] = {}
    install_name = MACOS_INSTALL_NAME.format(model_identifier=model_identifier)
    for triple in MACOS_TRIPLES:
        arch = triple.split("-")[0]
        env = release_env(target_dir, rustc, [f"-Clink-arg=-Wl,-install_name,{install_name}"])
        env.update(
            {
                # cargo-zigbuild runs `cargo` and finds zig through `python3 -m ziglang`: its venv
                # and Debian's cargo first
                "PATH": os.pathsep.join([str(zb.parent), str(Path(cargo).parent), env.get("PATH", "")]),
                "CARGO": cargo,
                "RUSTC": rustc,
                "RUSTC_BOOTSTRAP": "1",
                # zig cc behind a wrapper that keeps the export list and the minimum macOS version
                f"CARGO_TARGET_{triple.upper().replace('-', '_')}_LINKER": str(ROOT / "packaging" / "cdylib" / "macho-link"),
                "MRDAMPER_LINK_TRIPLE": triple,
                "MRDAMPER_MACOS_MINIMUM": MACOS_MINIMUM[arch],
                # without debug info cargo strips it (strip = "debuginfo"), which rustc does for
                # Apple targets with rust-objcopy, a tool Debian's Rust does not ship; there is
                # nothing to strip
                "CARGO_PROFILE_RELEASE_STRIP": "false",
                # bindgen cannot read zig's macOS headers: the bindings are those of the Linux
                # target of the same architecture, whose FMI types are the same
                # (tests/platforms/fmi_layouts.py checks that, release_binaries compares the
                # bindings with the Linux build's); freestanding, so that clang's own stdint.h
                # needs no C library, and an empty stdlib.h (bindgen_stub_include)
                f"BINDGEN_EXTRA_CLANG_ARGS_{triple}":
                    f"--target={arch}-unknown-linux-gnu -ffreestanding -I{bindgen_stub_include(target_dir)} -I{clang_include()}",
            }
        )
        cmd = [str(zb), "zigbuild", "--release", "-Zbuild-std=std,panic_unwind", "--target", triple,
               "--manifest-path", str(CDYLIB_MANIFEST), "--target-dir", str(target_dir)]
        run_build(cmd, env, f"macOS {arch}")
        thin[f"{arch}-darwin"] = target_dir / triple / "release" / "libmrdamper_fmu.dylib"
    universal = target_dir / "universal-apple-darwin" / "release" / "libmrdamper_fmu.dylib"
    universal.parent.mkdir(parents=True, exist_ok=True)
    lipo = tool("llvm-lipo-14", "llvm-lipo", "lipo", hint="apt llvm-14")
    run_tool([lipo, "-create", "-output", str(universal), *[str(p) for p in thin.values()]])
    # the universal binary holds the thin ones unchanged: FMI 2.0 and FMI 3.0 ship the same code
    for tuple_, path in thin.items():
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "slice"
            run_tool([lipo, str(universal), "-thin", {"aarch64-darwin": "arm64", "x86_64-darwin": "x86_64"}[tuple_], "-output", str(out)])
            if out.read_bytes() != path.read_bytes():
                fail(f"the {tuple_} slice of {universal} is not {path}")
    return universal, thin


# Per platform, in the documentation's platform list of a --platforms build: what the binary is
# and how far it is tested.
PLATFORM_NOTES = {
    "linux64": "x86-64, {detail}; runs every test",
    "win64": "x86-64 Windows 10 or later, MinGW-w64 build; run under wine by tests/platforms/run",
    "darwin64": "universal x86-64 + arm64, {detail}; built and inspected, not run",
    "x86_64-linux": "{detail}; runs every test",
    "x86_64-windows": "Windows 10 or later, MinGW-w64 build; run under wine by tests/platforms/run",
    "x86_64-darwin": "{detail}; built and inspected, not run",
    "aarch64-darwin": "{detail}; built and inspected, not run",
}
# The machines the binaries of a --platforms build are for.
RELEASE_ARCHITECTURES = {"linux64": ["x86_64"], "win64": ["x86_64"], "darwin64": ["aarch64", "x86_64"]}


def platform_label(name: str, detail: str) -> str:
    note = PLATFORM_NOTES.get(name)
    return f"{name} ({note.format(detail=detail)})" if note else name


# Set in the build_fmu.py run from the snapshot: the checkout it was taken from.
SNAPSHOT_OF = "MRDAMPER_SNAPSHOT_OF"


def snapshot_sources(dest: Path) -> tuple[int, int]:
    """Copies the checkout's files (git's tracked and untracked-but-not-ignored ones, as they are
    in the working tree) to `dest`, so that every platform of one --platforms build is built from
    the same sources: the builds take many minutes, and an edit in between would otherwise give
    binaries of different code in one FMU. Only changed files are rewritten (with their times), so
    that cargo's fingerprints of an earlier snapshot stay valid. (files, files rewritten)"""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT, capture_output=True, check=False,
    )
    if listed.returncode != 0:
        fail(f"--platforms builds from a snapshot of the git checkout: git ls-files failed: {listed.stderr.decode().strip()}")
    files = sorted({f for f in listed.stdout.decode().split("\0") if f and (ROOT / f).is_file()})
    rewritten = 0
    for name in files:
        src, dst = ROOT / name, dest / name
        if dst.is_file() and not dst.is_symlink() and not src.is_symlink() and dst.read_bytes() == src.read_bytes():
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        if dst.is_symlink() or dst.exists():
            dst.unlink()
        if src.is_symlink():
            dst.symlink_to(os.readlink(src))
        else:
            shutil.copy2(src, dst)
        rewritten += 1
    keep = set(files)
    for path in sorted(dest.rglob("*"), reverse=True):  # files gone from the checkout, then empty folders
        rel = path.relative_to(dest).as_posix()
        if (path.is_file() or path.is_symlink()) and rel not in keep:
            path.unlink()
        elif path.is_dir() and not path.is_symlink() and not any(path.iterdir()):
            path.rmdir()
    return len(files), rewritten


def release_binaries(platforms: list[str], target_dir: Path, model_identifier: str) -> tuple[dict[str, Path], dict[str, Path]]:
    """Builds the binaries of `platforms`: (FMI 2.0 platform -> path, FMI 3.0 tuple -> path of a
    binary that replaces the FMI 2.0 one in that folder)."""
    fmi2: dict[str, Path] = {}
    fmi3: dict[str, Path] = {}
    for p in platforms:
        if p == "linux":
            fmi2["linux64"] = build_linux(target_dir)
        elif p == "windows":
            fmi2["win64"] = build_windows(target_dir)
        elif p == "macos":
            fmi2["darwin64"], thin = build_macos(target_dir, model_identifier)
            fmi3.update(thin)
    # the macOS builds' FMI bindings, made for a Linux target, are the Linux build's
    if "macos" in platforms and "linux" in platforms:
        linux = fmi_sys_bindings(target_dir, host_triple())
        for triple in MACOS_TRIPLES:
            mac = fmi_sys_bindings(target_dir, triple)
            if not linux or mac != linux:
                fail(f"the FMI bindings of the {triple} build differ from the Linux build's "
                     f"({sorted(mac)} against {sorted(linux)})")
        print("build_fmu.py: check: the macOS builds' FMI bindings are the Linux build's, byte for byte", file=sys.stderr)
    return fmi2, fmi3


# ---- documentation ------------------------------------------------------------------------


def fmt_number(text: str | None) -> str:
    return "" if text is None else html.escape(text)


def variables(root: ET.Element) -> list[tuple[ET.Element, ET.Element]]:
    """(variable, element with its type attributes) of each variable: the ScalarVariable and its
    type element in FMI 2.0, the typed element (Float64, Int32, ...) twice in FMI 3.0."""
    if root.get("fmiVersion") == "2.0":
        return [(sv, next(iter(sv))) for sv in root.find("ModelVariables")]
    return [(v, v) for v in root.find("ModelVariables")]


def variable_rows(root: ET.Element, causality: str) -> list[dict]:
    rows = []
    for sv, typ in variables(root):
        if sv.get("causality", "local") != causality:
            continue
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


def for_version(template: str, version: str) -> str:
    """The template's text for FMI `version` ("2", "3"): its own <!--fmiN-->...<!--/fmiN-->
    blocks without the markers, the other version's blocks removed, @FMI@ the function prefix."""
    blocks = re.compile(r"<!--fmi([23])-->(.*?)<!--/fmi\1-->", re.DOTALL)
    text = blocks.sub(lambda m: m.group(2) if m.group(1) == version else "", template)
    if re.search(r"<!--/?fmi\d-->", text):
        fail("documentation template: unbalanced <!--fmiN--> markers")
    return text.replace("@FMI@", f"fmi{version}")


def documentation(root: ET.Element, platforms: list[str]) -> str:
    cs = root.find("CoSimulation")
    fmi3 = root.get("fmiVersion", "").startswith("3")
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
    text = for_version(TEMPLATE.read_text(encoding="utf-8"), "3" if fmi3 else "2")
    independent = [sv for sv, _ in variables(root) if sv.get("causality") == "independent"]
    scalars = {
        "@MODEL_NAME@": root.get("modelName", ""),
        "@MODEL_IDENTIFIER@": cs.get("modelIdentifier", ""),
        "@DESCRIPTION@": root.get("description", ""),
        "@VERSION@": root.get("version", ""),
        "@GUID@": root.get("instantiationToken" if fmi3 else "guid", ""),
        "@GENERATION_TOOL@": root.get("generationTool", ""),
        "@PLATFORMS@": ", ".join(platforms),
        "@FMI_VERSION@": root.get("fmiVersion", ""),
    }
    # (marked up below, as a table cell is)
    markup = {
        "@INDEPENDENT@": ", ".join(
            f"{code(v.get('name', ''))} (value reference {html.escape(v.get('valueReference', ''))})"
            for v in independent
        ),
    }
    for key, value in scalars.items():
        text = text.replace(key, html.escape(value))
    for key, value in {**tables, **markup}.items():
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


def write_fmu(output: Path, model_description: bytes, binaries: list[tuple[str, bytes]], doc: str) -> None:
    """The zip `output`: modelDescription.xml, each (archive name, bytes) binary,
    documentation/index.html; written to a temporary file first."""
    output.parent.mkdir(parents=True, exist_ok=True)
    tmp = output.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w") as zf:
        add_file(zf, "modelDescription.xml", model_description)
        for arcname, data in binaries:
            add_file(zf, arcname, data, executable=True)
        add_file(zf, "documentation/index.html", doc.encode("utf-8"))
    os.replace(tmp, output)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--target", help="Rust target triple to build for (default: the host)")
    parser.add_argument(
        "--add-binary",
        action="append",
        default=[],
        metavar="PLATFORM=PATH",
        help="add a binary built elsewhere, e.g. win64=path/to/mrdamper_fmu.dll (repeatable; FMI 2.0 "
        "platform names, the FMI 3.0 platform tuple follows from the binary)",
    )
    parser.add_argument("--output", type=Path, help="FMU path (default: <target dir>/fmu/MRDamper.fmu)")
    parser.add_argument(
        "--output-fmi3",
        type=Path,
        help="FMI 3.0 FMU path (default: the FMI 2.0 FMU's, with -fmi3 before .fmu: <target dir>/fmu/MRDamper-fmi3.fmu)",
    )
    parser.add_argument("--no-build", action="store_true", help="package the existing build, do not run cargo")
    parser.add_argument(
        "--keep-debug",
        action="store_true",
        help="package the binary as built, with its line tables (default: debug sections stripped)",
    )
    parser.add_argument(
        "--platforms",
        help="build, check and package the binaries of these platforms (comma-separated: linux, windows, "
        "macos; cross-built here, scripts/release installs the tools) instead of the host's",
    )
    parser.add_argument(
        "--cross-target-dir",
        type=Path,
        help="cargo target directory of the --platforms builds (default: <target dir>/cross)",
    )
    args = parser.parse_args()

    root = ET.parse(MODEL_DESCRIPTION).getroot()
    model_identifier = root.find("CoSimulation").get("modelIdentifier")
    if not MODEL_DESCRIPTION_FMI3.is_file():
        fail(f"{MODEL_DESCRIPTION_FMI3} is missing (build.rs generates it: MRDAMPER_BLESS=1 cargo build)")
    root3 = ET.parse(MODEL_DESCRIPTION_FMI3).getroot()
    # build.rs keeps the committed FMI 3.0 file current; this catches a --no-build run on a stale one
    if (root3.get("instantiationToken"), root3.find("CoSimulation").get("modelIdentifier")) != (
        root.get("guid"),
        model_identifier,
    ):
        fail(f"{MODEL_DESCRIPTION_FMI3} does not match {MODEL_DESCRIPTION} (run cargo build, which checks it)")

    fmi3_thin: dict[str, Path] = {}  # FMI 3.0 tuple -> its own binary instead of the FMI 2.0 one
    release = args.platforms is not None
    if release:
        platforms = [p.strip() for p in args.platforms.split(",") if p.strip()]
        unknown = [p for p in platforms if p not in RELEASE_PLATFORMS]
        if unknown or not platforms or len(set(platforms)) != len(platforms):
            fail(f"--platforms {args.platforms!r}: a list of distinct names from {', '.join(RELEASE_PLATFORMS)}")
        if args.target or args.no_build or args.keep_debug:
            fail("--platforms builds every binary itself: no --target, --no-build or --keep-debug with it")
        if not os.environ.get(SNAPSHOT_OF):
            # this run only takes the snapshot; the build_fmu.py in it builds and packages
            target_dir = target_directory()
            cross = (args.cross_target_dir or target_dir / "cross").resolve()
            source = cross / "source"
            count, rewritten = snapshot_sources(source)
            print(f"build_fmu.py: building from a snapshot of the checkout in {source} ({count} files, {rewritten} rewritten)", file=sys.stderr)
            output = (args.output or target_dir / "fmu" / f"{model_identifier}.fmu").resolve()
            output3 = (args.output_fmi3 or output.with_name(f"{output.stem}-fmi3{output.suffix or '.fmu'}")).resolve()
            cmd = [sys.executable, str(source / "packaging" / "build_fmu.py"), "--platforms", args.platforms,
                   "--cross-target-dir", str(cross), "--output", str(output), "--output-fmi3", str(output3)]
            for spec in args.add_binary:
                name, _, path = spec.partition("=")
                cmd += ["--add-binary", f"{name}={Path(path).resolve()}"]
            env = dict(os.environ, **{SNAPSHOT_OF: str(ROOT)})
            if "macos" in platforms:
                env["MRDAMPER_CARGO_ZIGBUILD"] = str(zigbuild())
            sys.exit(subprocess.run(cmd, env=env).returncode)
        if not (args.cross_target_dir and args.output and args.output_fmi3):
            fail(f"{SNAPSHOT_OF} is set: --cross-target-dir, --output and --output-fmi3 are required")
        target_dir = args.cross_target_dir
        binaries, fmi3_thin = release_binaries(platforms, args.cross_target_dir, model_identifier)
    else:
        target_dir = target_directory()
        triple = args.target or host_triple()
        platform, artifact, ext = platform_of(triple)
        if not args.no_build:
            cargo_build(args.target, target_dir)
        build_dir = target_dir / args.target / "release" if args.target else target_dir / "release"
        binaries = {platform: build_dir / artifact}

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

    # each binary as packaged, once for both FMUs
    packaged = {name: binary_bytes(binaries[name], strip=not args.keep_debug) for name in sorted(binaries)}
    fmi2_binaries = [
        (f"binaries/{name}/{model_identifier}{PLATFORMS[name]}", data) for name, data in packaged.items()
    ]
    fmi3_folders: dict[str, str] = {}  # FMI 3.0 platform tuple -> FMI 2.0 platform
    for name, data in packaged.items():
        for tuple_ in fmi3_tuples(name, data, binaries[name]):
            if tuple_ in fmi3_folders:
                fail(f"the binaries for {fmi3_folders[tuple_]} and {name} are both for {tuple_}")
            fmi3_folders[tuple_] = name
    fmi3_packaged = {
        tuple_: binary_bytes(fmi3_thin[tuple_], strip=True) if tuple_ in fmi3_thin else packaged[name]
        for tuple_, name in fmi3_folders.items()
    }
    fmi3_binaries = [
        (f"binaries/{tuple_}/{model_identifier}{PLATFORMS[name]}", fmi3_packaged[tuple_])
        for tuple_, name in sorted(fmi3_folders.items())
    ]
    labels2, labels3 = sorted(binaries), sorted(fmi3_folders)
    if release:
        # every binary as it goes into the FMUs; any problem stops the build before they are written
        problems = []
        details: dict[str, str] = {}
        checked = [(name, name, data, RELEASE_ARCHITECTURES.get(name, architectures(data))) for name, data in packaged.items()]
        checked += [
            (tuple_, fmi3_folders[tuple_], fmi3_packaged[tuple_], [tuple_.split("-")[0]]) for tuple_ in sorted(fmi3_thin)
        ]
        for label, name, data, archs in checked:
            found, summary, details[label] = check_binary(name, data, archs, model_identifier)
            print(f"build_fmu.py: check {label}: {summary}: {'FAILED' if found else 'ok'}", file=sys.stderr)
            problems += [f"{label}: {p}" for p in found]
        if problems:
            fail("the binaries fail their checks:\n  " + "\n  ".join(problems))
        for tuple_, name in fmi3_folders.items():
            details.setdefault(tuple_, details[name])
        labels2 = [platform_label(n, details[n]) for n in labels2]
        labels3 = [platform_label(t, details[t]) for t in labels3]

    output = args.output or target_dir / "fmu" / f"{model_identifier}.fmu"
    output3 = args.output_fmi3 or output.with_name(f"{output.stem}-fmi3{output.suffix or '.fmu'}")
    if output3.resolve() == output.resolve():
        fail(f"--output and --output-fmi3 are the same file: {output}")
    write_fmu(output, MODEL_DESCRIPTION.read_bytes(), fmi2_binaries, documentation(root, labels2))
    write_fmu(output3, MODEL_DESCRIPTION_FMI3.read_bytes(), fmi3_binaries, documentation(root3, labels3))
    print(output)
    print(output3)


if __name__ == "__main__":
    main()
