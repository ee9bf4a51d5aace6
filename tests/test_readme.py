"""The README shows what a run gives: its sample output of scripts/paper is a fresh run's, its
numbers are the reference CLI's, and its Python snippets run as written (without warnings)."""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
import sys

import pytest

from fmu_harness import ROOT

README = (ROOT / "README.md").read_text()


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


def test_sample_output_of_scripts_paper_is_a_fresh_run(fmu_path):
    marked = re.search(r"<!-- run_paper_exp1 output[^>]*-->\n```\n(.*?)```\n<!-- end -->", README, flags=re.S)
    assert marked, "the README's sample output block is missing its markers"
    shown = marked.group(1)
    run = subprocess.run([sys.executable, str(ROOT / "examples" / "run_paper_exp1.py"), "--fmu", str(fmu_path),
                          "--preset", "alvarez2002"], capture_output=True, text=True, check=True)
    assert run.stdout.startswith(shown), f"README:\n{shown}\nrun:\n{run.stdout}"


def _summary_numbers(cli, *args) -> list[float]:
    return [float(x) for x in re.findall(r"NRMSE [^:]*: ([0-9.]+) %", cli.summary(*args))]


@pytest.mark.parametrize("preset", ["alvarez2002", "spencer1997"])
@pytest.mark.parametrize("identifier", ["paper", "bank", "bw"])
def test_results_table_is_the_clis(cli, preset, identifier):
    row = re.search(rf"^\| {preset} \| {identifier} \| (.*) \|$", README, flags=re.M)
    assert row, f"no README row for {preset}, {identifier}"
    shown = [float(x) for x in re.findall(r"([0-9]+\.[0-9]+)", row.group(1))]
    common = ("--preset", preset, "--identifier", identifier)
    expected = (_summary_numbers(cli, "simulate", "--scenario", "paper-exp1", *common)
                + _summary_numbers(cli, "simulate", "--scenario", "paper-exp2", *common)
                + _summary_numbers(cli, "simulate", "--scenario", "broadband", *common))
    assert shown == expected, (shown, expected)


@pytest.mark.parametrize("identifier, label", [("bank", "observer bank"), ("bw", "Bouc-Wen bank")])
def test_recovered_values_are_the_clis(cli, identifier, label):
    text = cli.summary("simulate", "--scenario", "paper-exp1", "--preset", "spencer1997", "--identifier", identifier)
    m = re.search(r"F_y = (\S+) / (\S+) / (\S+) N and c = (\S+) / (\S+) / (\S+) N s/m .* k = (\S+) N/m, f0 = (\S+) N",
                  text)
    assert m, text
    fy, c, k, f0 = [float(x) for x in m.groups()[:3]], [float(x) for x in m.groups()[3:6]], float(m[7]), float(m[8])
    row = re.search(rf"^\| {label} \| (.*) \|$", README, flags=re.M)
    assert row, "no recovered-values row"
    shown = [float(x.replace("−", "-")) for x in re.findall(r"−?[0-9]+(?:\.[0-9]+)?", row.group(1).replace(" / ", " "))]
    # F_y to 0.1 N, c and k to 1 N·s/m or N/m, f0 to 0.01 N, as printed
    assert shown[:3] == fy and shown[3:6] == [round(x) for x in c] and shown[6] == round(k) and shown[7] == f0, (
        shown, fy, c, k, f0)


def test_python_snippets_run_without_warnings(fmu_path, monkeypatch, capfd):
    snippets = _blocks("python")
    assert len(snippets) >= 2, "the README's quick start has two Python snippets"
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("MRDAMPER_FMU", str(fmu_path))
    for code in snippets:
        code = code.replace('"target/fmu/MRDamper.fmu"', repr(str(fmu_path)))
        namespace: dict = {}
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            exec(compile(code, "README.md", "exec"), namespace)
        printed = out.getvalue() + "".join(capfd.readouterr())
        assert "missing input" not in printed and "warning" not in printed.lower(), printed
    # the quick start's claims
    assert abs(namespace["mr"].nrmse_exp1(namespace["exp1"]) - 0.01423) < 5e-6
