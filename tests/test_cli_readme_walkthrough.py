"""The README's "Using it on your own data" walk-through, run as written on the real Intel log:
every ``placelab`` command of steps 1-5 (info -> simulate -> train with its score -> classify
-> score) through the real entry point, and every line the README shows as printed output
(``# ...`` under a command) is in what the command printed. ~15 s: the walk-through's own
sizes, so that the README's numbers are the ones this commit prints."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from conftest import DATASETS_RAW
from placelab.cli.app import main
from test_cli_help import _consoles_follow_capsys  # noqa: F401  (autouse)

README = Path(__file__).resolve().parents[1] / "README.md"
_BASH = re.compile(r"^[ \t]*```bash[ \t]*\n(.*?)^[ \t]*```[ \t]*$", re.MULTILINE | re.DOTALL)


def walkthrough_steps(text: str) -> list[tuple[list[str], list[str]]]:
    """``(argv, shown output lines)`` per command of the section's bash blocks up to the
    first block that sets a shell variable (step 6, the own-map path, is measured by
    benchmarks/bench_intel_default.py)."""
    section = text.split("## Using it on your own data", 1)[1].split("\n## ", 1)[0]
    steps: list[tuple[list[str], list[str]]] = []
    for block in _BASH.findall(section):
        lines = [ln.strip() for ln in block.replace("\\\n", " ").splitlines() if ln.strip()]
        if any(re.match(r"^[A-Z]+=", ln) for ln in lines):
            break
        for ln in lines:
            if ln.startswith("placelab "):
                steps.append((shlex.split(ln.split("  #")[0])[1:], []))
            elif ln.startswith("#") and steps:
                steps[-1][1].append(ln.lstrip("#").strip())
    return steps


def _flat(text: str) -> str:
    return " ".join(text.replace("│", " ").split())


def test_the_walkthrough_is_found() -> None:
    steps = walkthrough_steps(README.read_text(encoding="utf-8"))
    assert [a[0] for a, _ in steps] == ["info", "simulate", "train", "classify", "score"]
    assert all(shown for _, shown in steps)


@pytest.mark.shared
def test_the_readme_walkthrough_prints_what_it_says(
    datasets_raw: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(tmp_path)
    steps = walkthrough_steps(README.read_text(encoding="utf-8"))
    for argv, shown in steps:
        argv = [a.replace("../shared/datasets-raw", str(DATASETS_RAW)) for a in argv]
        capsys.readouterr()
        assert main(argv) == 0, argv
        got = capsys.readouterr()
        printed = _flat(got.out + "\n" + got.err)
        for line in shown:
            if "..." in line:  # the README shortens this line
                line = line.split("...")[0]
            assert _flat(line) in printed, (argv[0], line)
