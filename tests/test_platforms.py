"""The release checks of packaging/build_fmu.py --platforms and the comparison of
tests/platforms/compare.py, on inputs made to pass and made to fail: a check that cannot fail
proves nothing. The cross builds and the wine tests themselves run in scripts/release
(tests/platforms/run); these tests need none of their tools but llvm-14's (scripts/setup
installs them). The FMI type layouts across targets (tests/platforms/fmi_layouts.py) need zig
and run in scripts/release.
"""

from __future__ import annotations

import math
import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from fmu_harness import load_script

ROOT = Path(__file__).resolve().parent.parent
PLATFORMS = ROOT / "tests" / "platforms"


build_fmu = load_script("packaging/build_fmu.py")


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
    assert {"sqrt", "fma", "floor", "ceil", "fabs"} <= build_fmu.EXACT_MATH
    assert not build_fmu.EXACT_MATH & build_fmu.PLATFORM_DEPENDENT_MATH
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


def test_compare_exact_fails_on_one_ulp(tmp_path):
    """--exact (tests/platforms/run's Windows-against-Linux criterion) fails on a single value
    one ulp off among many, on 0.0 against -0.0 and on another NaN payload, which have no
    relative difference; the tolerance passes those."""
    names = ["F", "theta1", "theta2"]
    rows = [[float(i), 1.0 / (i + 1), -2.0 ** -i] for i in range(200)]
    a = _rows(tmp_path / "a", names, rows)
    assert _compare(a, _rows(tmp_path / "same", names, [list(r) for r in rows]), "--exact").returncode == 0
    moved = [list(r) for r in rows]
    moved[150][1] = math.nextafter(moved[150][1], math.inf)
    one_ulp = _compare(a, _rows(tmp_path / "ulp", names, moved), "--exact")
    assert one_ulp.returncode == 1 and one_ulp.stdout.startswith("FAIL: 200 steps x 3 outputs, 199 steps bit-identical, "
                                                                 "1 of 600 values differ (first at step 150)"), one_ulp.stdout
    assert _compare(a, tmp_path / "ulp").returncode == 0  # 1 ulp is far below 1e-9
    zero = [list(r) for r in rows]
    zero[0][0] = -0.0
    assert _compare(a, _rows(tmp_path / "zero", names, zero), "--exact").returncode == 1
    assert _compare(a, tmp_path / "zero").returncode == 0
    quiet, payload = struct.unpack("<d", struct.pack("<Q", 0x7FF8000000000000))[0], struct.unpack(
        "<d", struct.pack("<Q", 0x7FF8000000000001))[0]
    nan_a = _rows(tmp_path / "nan_a", names, [[quiet, 1.0, 2.0]])
    nan_b = _rows(tmp_path / "nan_b", names, [[payload, 1.0, 2.0]])
    assert _compare(nan_a, nan_a, "--exact").returncode == 0
    assert _compare(nan_a, nan_b, "--exact").returncode == 1
    assert _compare(nan_a, nan_b).returncode == 0


def test_summary_reads_what_compare_writes(tmp_path):
    """tests/platforms/summary.py builds its tables from compare.py's --json lines and run's own
    (the harness, the states, the final states): a renamed key would fail here, not at the end
    of a release."""
    names = ["F", "theta1"]
    a = _rows(tmp_path / "a", names, [[1.0, 2.0], [3.0, 4.0]])
    b = _rows(tmp_path / "b", names, [[1.0, 2.0], [3.0, math.nextafter(4.0, 0.0)]])
    results = tmp_path / "results.jsonl"
    assert _compare(a, a, "--exact", "--json", results, "--label", "identifier_model=1 Windows vs Linux").returncode == 0
    assert _compare(a, b, "--exact", "--json", results, "--label",
                    "identifier_model=1 negative control (one value one ulp off)").returncode == 1
    assert _compare(a, a, "--exact", "--skip-a", 1, "--skip-b", 1, "--json", results, "--label",
                    "identifier_model=1 Windows state -> Linux").returncode == 0
    with results.open("a") as f:
        f.write('{"label": "harness 1", "model": "1", "checksum_linux": 1.5, "checksum_windows": 1.5, '
                '"checksum_rel": 0.0, "final_F_rel": 0.0}\n')
        f.write('{"label": "state1", "size_linux": 10, "size_windows": 10, "bytes_differ": 0}\n')
        f.write('{"label": "final state identifier_model=1 Windows state -> Linux", "size": 10, "same": true}\n')
    out = subprocess.run([sys.executable, str(PLATFORMS / "summary.py"), str(results)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "| 1 | 2 of 2 | 0 of 4 | ok, bit for bit |" in out.stdout
    assert "| 1 | one value one ulp off | 1 of 2 | 1 of 4 | 1 | 1.1e-16 | fails, as it must |" in out.stdout
    assert "| 1 | 10 / 10 | 0 | not run | not run | bit for bit (1 steps), final state the same bytes | not run |" in out.stdout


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


def test_processors_without_avx2_give_the_same_bits(tmp_path):
    """The banks' RLS is compiled twice and chosen at run time (AVX2, with FMA for the Bouc-Wen
    bank, or the x86-64 baseline). Both must give the same bits: the fused multiply-adds are
    exact in both (the instruction, or the libm crate's fma; not the C library's, which MinGW's
    is not). Under qemu's user-mode emulation of a processor without AVX, AVX2 and FMA
    (Nehalem) the default Linux build runs 4 s of experiment 1 from the same input file as the
    native run, for every identifier model: every output of every step must be the same bytes."""
    qemu = shutil.which("qemu-x86_64")
    assert qemu, "qemu-x86_64 (Debian qemu-user): run scripts/setup"
    so = ROOT / "target" / "release" / "libmrdamper_fmu.so"
    assert so.is_file(), "no default build: python3 packaging/build_fmu.py"
    fmucheck, probe = tmp_path / "fmucheck", tmp_path / "probe"
    subprocess.run(["cc", "-O2", "-o", str(fmucheck), str(ROOT / "tests" / "platforms" / "fmucheck.c"), "-ldl", "-lm"], check=True)
    # what the emulated processor reports: the dispatch (std's is_x86_feature_detected, CPUID)
    # sees the same
    (tmp_path / "probe.c").write_text(
        '#include <stdio.h>\nint main(void) { __builtin_cpu_init(); printf("%d %d %d\\n", '
        '__builtin_cpu_supports("avx"), __builtin_cpu_supports("avx2"), __builtin_cpu_supports("fma")); return 0; }\n')
    subprocess.run(["cc", "-O2", "-o", str(probe), str(tmp_path / "probe.c")], check=True)
    old_cpu = [qemu, "-cpu", "Nehalem"]
    assert subprocess.run([*old_cpu, str(probe)], capture_output=True, text=True, check=True).stdout.split() == ["0", "0", "0"]
    md = ROOT / "modelDescription" / "modelDescription.xml"
    inputs = tmp_path / "in.txt"
    subprocess.run([str(fmucheck), "inputs", str(inputs), "4", "0.001"], check=True)
    for model in (1, 2, 3):
        native, emulated = tmp_path / f"native{model}", tmp_path / f"nehalem{model}"
        args = ["run", str(so), str(md), str(inputs)]
        subprocess.run([str(fmucheck), *args, str(native), f"identifier_model={model}"], check=True)
        subprocess.run([*old_cpu, str(fmucheck), *args, str(emulated), f"identifier_model={model}"], check=True, timeout=600)
        a, b = native.read_bytes(), emulated.read_bytes()
        assert len(a) > 4000 * 69 * 8
        assert a == b, f"identifier_model={model}: the baseline x86-64 path gives other bits than the AVX2 one"
