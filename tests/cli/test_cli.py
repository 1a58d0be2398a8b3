"""The usdies command line: inspect prints a table or JSON per file, fails only what fails."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import pytest
from ies_text import ies_text, ldt_text

import usdies
from usdies.cli import main


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    status = main(list(argv), stdout=out, stderr=err)
    return status, out.getvalue(), err.getvalue()


def files(tmp_path: Path) -> tuple[Path, Path, Path]:
    good = tmp_path / "good.ies"
    good.write_text(ies_text(horizontal=(0, 90, 180), keywords=("[TEST] 1", "[LUMINAIRE] Spot")))
    ldt = tmp_path / "good.ldt"
    ldt.write_text(ldt_text(values=[100, 50, 0]))
    bad = tmp_path / "bad.ies"
    bad.write_text(ies_text().replace("100 101 102", "100 x 102"))
    return good, ldt, bad


def test_inspect_table(tmp_path: Path) -> None:
    good, ldt, _ = files(tmp_path)
    status, out, err = run("inspect", str(good), str(ldt))
    assert status == 0 and not err
    assert "ies LM-63-2002" in out and "symmetry bilateral-0-180" in out
    assert "3 angles, 0 to 90 deg" in out and "max intensity  302 cd" in out
    assert "eulumdat EULUMDAT" in out and "1 x 1000 lm" in out and "Spot" in out
    assert "luminaire 800 lm declared" in out     # EULUMDAT: LORL 80% x 1000 lm


def test_inspect_json_one_object_per_file_and_failures_reported(tmp_path: Path) -> None:
    good, ldt, bad = files(tmp_path)
    status, out, _ = run("inspect", "--json", str(good), str(bad), str(ldt))
    assert status == 1
    rows = [json.loads(line) for line in out.splitlines()]
    assert [r["path"] for r in rows] == [str(good), str(bad), str(ldt)]
    assert rows[0]["max_candela"] == 302 and rows[0]["vertical_angles"]["count"] == 3
    assert rows[0]["flux_lm"] > 0 and rows[0]["luminaire_flux_lm"] is None
    assert rows[0]["lamp_flux_lm"] == 1000           # IES: 1 lamp x 1000 lm
    assert rows[2]["luminaire_flux_lm"] == 800.0     # LORL 80% x 1000 lm
    assert rows[1]["line"] == 6 and "expected a number, found 'x'" in rows[1]["error"]
    assert rows[2]["format"] == "eulumdat" and rows[2]["lamp_flux_lm"] == 1000
    assert "declared_flux_lm" not in rows[0]


def test_lamp_flux_is_the_first_lamp_sets_never_the_sum(tmp_path: Path) -> None:
    # further EULUMDAT lamp sets are alternative equipment: the reader converts cd/klm with
    # the first set's flux, and inspect reports that flux, not 1000 + 3000 lm
    two = tmp_path / "two-sets.ldt"
    two.write_text(ldt_text(values=[100, 50, 0], lamp_sets=(
        (1, "LED", 1000.0, "3000K", "80", 12.0), (2, "T5", 3000.0, "4000K", "85", 28.0))))
    status, out, _ = run("inspect", "--json", str(two))
    assert status == 0
    (row,) = [json.loads(line) for line in out.splitlines()]
    assert row["lamp_flux_lm"] == 1000 and row["luminaire_flux_lm"] == 800.0
    assert row["max_candela"] == 100                  # 100 cd/klm x 1000 lm / 1000
    p = usdies.read_profile(two)
    assert p.eulumdat is not None and len(p.eulumdat.lamp_sets) == 2
    assert usdies.lamp_flux(p) == 1000 and usdies.luminaire_flux(p) == 800.0


def test_format_choices_come_from_the_registry(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    assert usdies.format_names() == tuple(usdies.FORMATS) == ("ies", "eulumdat", "tm33")
    assert main(["inspect", "--help"]) == 0   # argparse prints the help to sys.stdout
    assert "{" + ",".join(usdies.format_names()) + "}" in capsys.readouterr().out
    good, ldt, _ = files(tmp_path)
    tm33 = tmp_path / "good.tm33"
    usdies.write_profile(usdies.read_profile(good), tm33, format="tm33")
    for name in usdies.format_names():
        source = {"ies": good, "eulumdat": ldt, "tm33": tm33}[name]
        status, out, _ = run("inspect", "--json", "--format", name, str(source))
        assert status == 0 and json.loads(out)["format"] == name
    status, _, _ = run("inspect", "--format", "csv", str(good))
    assert status == 2


def test_inspect_reads_a_misnamed_file_with_a_warning(tmp_path: Path) -> None:
    _, ldt, _ = files(tmp_path)
    misnamed = tmp_path / "really-eulumdat.ies"
    misnamed.write_bytes(ldt.read_bytes())
    status, out, _ = run("inspect", "--json", str(misnamed))
    assert status == 0
    row = json.loads(out)
    assert row["format"] == "eulumdat"
    assert row["diagnostics"][0]["code"] == "format-mismatch"
    assert row["diagnostics"][0]["severity"] == "warning" and row["diagnostics"][0]["line"] == 1
    status, out, _ = run("inspect", "--json", "--strict", str(misnamed))
    assert status == 1 and json.loads(out)["line"] == 1


def test_inspect_errors_go_to_stderr_with_file_and_line(tmp_path: Path) -> None:
    good, _, bad = files(tmp_path)
    status, out, err = run("inspect", str(bad), str(good), str(tmp_path / "missing.ies"))
    assert status == 1
    assert f"{bad}:6:22:" in err and "missing.ies: no such file" in err
    assert str(good) in out


def test_usage_errors_return_2_without_exiting() -> None:
    status, _, _ = run("inspect")
    assert status == 2
    status, _, _ = run("bogus")
    assert status == 2


def test_console_script_and_module_entry_point(tmp_path: Path) -> None:
    good, _, bad = files(tmp_path)
    r = subprocess.run([sys.executable, "-m", "usdies", "inspect", "--json", str(good),
                        str(bad)], capture_output=True, text=True, check=False)
    assert r.returncode == 1 and len(r.stdout.splitlines()) == 2


@pytest.mark.parametrize("json_out", [False, True])
def test_a_reader_that_goes_away_ends_the_command_quietly(tmp_path: Path,
                                                          json_out: bool) -> None:
    """`usdies inspect ... | head -1`: when the pipe's reader closes it, the command stops
    with status 141 (128 + SIGPIPE, as a shell reports a command that signal ended) and says
    nothing (it said "error: Broken pipe", and the interpreter's last flush could complain
    again)."""
    ies, ldt, _ = files(tmp_path)
    many = [str(ies), str(ldt)] * 400    # more output than a pipe holds
    proc = subprocess.Popen([sys.executable, "-m", "usdies", "inspect",
                             *(["--json"] if json_out else []), *many],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.read(10)
    proc.stdout.close()   # the reader goes away, as head does
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141, err
    assert err == "", err
