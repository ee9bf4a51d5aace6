"""The release checks of packaging/build_fmu.py --platforms and the comparison of
tests/platforms/compare.py, on inputs made to pass and made to fail: a check that cannot fail
proves nothing. The cross builds and the wine tests themselves run in scripts/release
(tests/platforms/run); these tests need none of their tools but llvm-14's (scripts/setup
installs them). The FMI type layouts across targets (tests/platforms/fmi_layouts.py) need zig
and run in scripts/release.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PLATFORMS = ROOT / "tests" / "platforms"


def _load_build_fmu():
    spec = importlib.util.spec_from_file_location("build_fmu", ROOT / "packaging" / "build_fmu.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


build_fmu = _load_build_fmu()


def test_export_list_is_names_rs():
    names = build_fmu.fmi_exports()
    assert len(names) == len(set(names))
    assert sum(n.startswith("fmi2") for n in names) == 34
    assert sum(n.startswith("fmi3") for n in names) == 75
    assert "fmi2DoStep" in names and "fmi3DoStep" in names


def test_system_libraries_only():
    assert build_fmu.disallowed("win64", ["KERNEL32.dll", "msvcrt.dll", "api-ms-win-core-synch-l1-2-0.dll",
                                          "bcryptprimitives.dll", "ntdll.dll"]) == []
    # MinGW's runtime DLLs are not on a Windows machine
    assert build_fmu.disallowed("win64", ["KERNEL32.dll", "libwinpthread-1.dll", "libgcc_s_seh-1.dll"]) == [
        "libwinpthread-1.dll", "libgcc_s_seh-1.dll"]
    assert build_fmu.disallowed("darwin64", ["/usr/lib/libSystem.B.dylib"]) == []
    assert build_fmu.disallowed("darwin64", ["/usr/lib/libSystem.B.dylib", "/opt/homebrew/lib/libz.dylib",
                                             "@rpath/libstd.dylib"]) == ["/opt/homebrew/lib/libz.dylib", "@rpath/libstd.dylib"]
    assert build_fmu.disallowed("linux64", ["libc.so.6", "libm.so.6", "libgcc_s.so.1"]) == []
    assert build_fmu.disallowed("linux64", ["libc.so.6", "libstdc++.so.6"]) == ["libstdc++.so.6"]


def test_build_paths_are_found():
    paths = build_fmu.build_paths()
    assert str(ROOT) + "/" in paths and "/root/" in paths
    clean = b"\0panicked at /mrdamper/src/model/plant.rs\0/rustc/abc/library/core/src/lib.rs\0"
    assert build_fmu.leaked_paths(clean, paths) == []
    dirty = clean + f"{ROOT}/src/fmi/fmi2.rs\0".encode() + b"/root/.cargo/registry/src/x/lib.rs\0"
    assert build_fmu.leaked_paths(dirty, paths) == [f"{ROOT}/src/fmi/fmi2.rs", "/root/.cargo/registry/src/x/lib.rs"]


def test_remapped_prefixes_longest_last():
    # rustc applies the last matching --remap-path-prefix: the snapshot inside the target
    # directory must come after the target directory
    flags = build_fmu.remap_flags(ROOT / "target" / "cross", shutil.which("rustc") or "rustc")
    prefixes = [f.split("=", 1)[1].rsplit("=", 1)[0] for f in flags]
    assert [len(p) for p in prefixes] == sorted(len(p) for p in prefixes)
    assert str(ROOT) in prefixes and str(ROOT / "target" / "cross") in prefixes


def test_check_binary_on_the_default_linux_build(tmp_path):
    """The default (not --platforms) Linux binary: exactly the FMI exports and system libraries;
    the same bytes with this checkout's path in a string are reported. (scripts/setup installs
    the llvm-14 tools; scripts/test builds the binary before the Python tests.)"""
    assert shutil.which("llvm-nm-14") and shutil.which("llvm-readobj-14"), "llvm-14 tools: run scripts/setup"
    so = ROOT / "target" / "release" / "libmrdamper_fmu.so"
    assert so.is_file(), "no default build: python3 packaging/build_fmu.py"
    data = build_fmu.binary_bytes(so, strip=True)
    problems, summary, detail = build_fmu.check_binary("linux64", data, ["x86_64"], "MRDamper")
    assert "109 exports (34 fmi2, 75 fmi3, 0 other)" in summary
    assert detail.startswith("glibc ")
    # the default build is not remapped: it holds this checkout's paths (panic locations)
    assert [p for p in problems if not re.match(r"holds \d+ build path", p)] == []
    # a path added to those bytes is found among all the others, wherever it lands in the
    # list (a file name no source has, so it cannot be there already)
    added = f"{ROOT}/src/model/not_a_source_file.rs"
    dirty = data + f"\0{added}\0".encode()
    paths = build_fmu.build_paths()
    assert added not in build_fmu.leaked_paths(data, paths)
    assert set(build_fmu.leaked_paths(dirty, paths)) - set(build_fmu.leaked_paths(data, paths)) == {added}
    problems, _, _ = build_fmu.check_binary("linux64", dirty, ["x86_64"], "MRDamper")
    count = len(build_fmu.leaked_paths(dirty, paths))
    assert any(p.startswith(f"holds {count} build path(s)") for p in problems), problems
    # no C-library math whose bits differ between platforms (src/model/math.rs): checked on the
    # names the binary imports; one of them among those names is reported
    imports = build_fmu.imported_names("linux64", so)
    assert "malloc" in imports and not set(imports) & build_fmu.PLATFORM_DEPENDENT_MATH
    assert {"exp", "expm1", "pow", "sinf"} <= build_fmu.PLATFORM_DEPENDENT_MATH
    assert not {"sqrt", "fma", "floor", "ceil", "fabs"} & build_fmu.PLATFORM_DEPENDENT_MATH
    # a binary that takes expm1 and exp from the C library is reported
    src = tmp_path / "uses_libm.c"
    src.write_text("#include <math.h>\ndouble f(double x) { return expm1(x) + exp(-x); }\n")
    lib = tmp_path / "uses_libm.so"
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-fno-builtin", "-o", str(lib), str(src), "-lm"], check=True)
    problems, _, _ = build_fmu.check_binary("linux64", lib.read_bytes(), ["x86_64"], "MRDamper")
    assert any(p.startswith("imports the C library's exp, expm1:") for p in problems), problems
    # a wrong machine is reported
    problems, _, _ = build_fmu.check_binary("linux64", data, ["aarch64"], "MRDamper")
    assert any("built for ['x86_64'], expected ['aarch64']" in p for p in problems)


def _rows(path: Path, names: list[str], rows: list[list[float]]) -> Path:
    path.write_bytes((" ".join(names) + "\n").encode() + b"".join(struct.pack(f"<{len(names)}d", *r) for r in rows))
    return path


def _compare(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(PLATFORMS / "compare.py"), *map(str, args)], capture_output=True, text=True)


def test_compare_tolerance_and_exactness(tmp_path):
    a = _rows(tmp_path / "a", ["F", "theta1"], [[1.0, 2.0], [3.0, -4.0], [0.0, 5.0]])
    near = _rows(tmp_path / "b", ["F", "theta1"], [[1.0, 2.0], [3.0 * (1 + 1e-12), -4.0], [0.0, 5.0]])
    far = _rows(tmp_path / "c", ["F", "theta1"], [[1.0, 2.0], [3.0, -4.0 * (1 + 1e-8)], [0.0, 5.0]])
    assert _compare(a, a, "--exact").returncode == 0
    ok = _compare(a, near)
    assert ok.returncode == 0 and "F " in ok.stdout and "1.000e-12" in ok.stdout  # listed: above 1e-15
    assert _compare(a, near, "--exact").returncode == 1
    bad = _compare(a, far)
    assert bad.returncode == 1 and "theta1" in bad.stdout and "FAIL" in bad.stdout
    # rows K.. of a run against a resumed file that starts at K
    tail = _rows(tmp_path / "d", ["F", "theta1"], [[0.0, 5.0]])
    assert _compare(a, tail, "--skip-a", 2, "--exact").returncode == 0
    assert _compare(a, tail, "--skip-a", 1, "--exact").returncode == 1
    # NaN only on one side is a difference of its own
    nan = _rows(tmp_path / "e", ["F", "theta1"], [[1.0, 2.0], [float("nan"), -4.0], [0.0, 5.0]])
    assert _compare(a, nan).returncode == 1


def test_compare_spread(tmp_path):
    """With --spread, an output may differ by up to 10 times what a perturbed run of A's binary
    moves it, and by 1e-9 where that run leaves it bit-identical (F here)."""
    names = ["F", "theta1"]
    a = _rows(tmp_path / "a", names, [[1.0, 2.0], [3.0, 4.0]])
    spread = _rows(tmp_path / "p", names, [[1.0, 2.0], [3.0, 4.0 * (1 + 1e-6)]])
    within = _rows(tmp_path / "b", names, [[1.0, 2.0 * (1 + 5e-6)], [3.0, 4.0]])
    beyond = _rows(tmp_path / "c", names, [[1.0, 2.0 * (1 + 1e-4)], [3.0, 4.0]])
    f_moved = _rows(tmp_path / "d", names, [[1.0 + 1e-8, 2.0], [3.0, 4.0]])
    assert _compare(a, within).returncode == 1  # 5e-6 > 1e-9 without the spread
    assert _compare(a, within, "--spread", spread).returncode == 0
    assert _compare(a, beyond, "--spread", spread).returncode == 1
    result = _compare(a, f_moved, "--spread", spread)
    assert result.returncode == 1 and "F " in result.stdout
    # the spread of a resumed file: its rows pair with A's rows from --skip-a on
    tail = _rows(tmp_path / "t", names, [[3.0, 4.0 * (1 + 5e-6)]])
    assert _compare(a, tail, "--skip-a", 1, "--spread", spread).returncode == 0


@pytest.mark.parametrize("identifier_model", [1, 2, 3])
def test_valgrind_runs_the_default_linux_build(tmp_path, identifier_model):
    """valgrind (callgrind for the benchmarks, memcheck and helgrind for the sanitizers' fallback)
    decodes every instruction the FMU executes, its AVX2+FMA paths included: Debian 12's
    valgrind 3.19 cannot decode vmovq xmm, xmm in its 66 0F D6 form, which LLVM emits for some
    vector code, and stops the program with SIGILL. A short run of experiment 1 through the C
    harness per identifier model, under valgrind's no-op tool."""
    assert shutil.which("valgrind"), "valgrind: run scripts/setup"
    so = ROOT / "target" / "release" / "libmrdamper_fmu.so"
    assert so.is_file(), "no default build: python3 packaging/build_fmu.py"
    harness = tmp_path / "harness"
    subprocess.run(["cc", "-O2", "-o", str(harness), str(ROOT / "benches" / "harness.c"), "-ldl", "-lm"], check=True)
    run = subprocess.run(["valgrind", "--tool=none", "--error-exitcode=3", str(harness), str(so),
                          str(ROOT / "modelDescription" / "modelDescription.xml"), "0.05", "0.001",
                          f"identifier_model={identifier_model}"], capture_output=True, text=True, timeout=300)
    assert "unhandled instruction" not in run.stderr and "Unrecognised instruction" not in run.stderr, run.stderr[-2000:]
    assert run.returncode == 0, run.stderr[-2000:]
    assert "checksum" in run.stdout
