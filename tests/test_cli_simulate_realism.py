"""``placelab simulate --realism / --without``: the domain randomisation switch."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from placelab.cli.app import main
from placelab.io import read_scanset
from placelab.sim import REALISM_PARTS, Realism, simulate_building


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


def _switches(meta: dict) -> dict[str, bool]:
    return {p: meta["realism"][p] for p in REALISM_PARTS}


def _on(r: Realism) -> dict[str, bool]:
    return {p: getattr(r, p) for p in REALISM_PARTS}


def _sim(tmp_path: Path, name: str, *extra: str) -> Path:
    out = tmp_path / name
    args = ["simulate", "--building", "fr52", "--scale", "0.05", "--runs", "1", "--sensor",
            "intel", "-o", str(out), *extra]  # fmt: skip
    assert main(args) == 0
    return out / "compact-0.npz"


def test_realism_none_is_the_clean_simulator(tmp_path: Path) -> None:
    s = read_scanset(_sim(tmp_path, "none", "--realism", "none"))
    ref = simulate_building("fr52", n_runs=1, laser="intel", scale=0.05, realism=Realism.none())
    np.testing.assert_array_equal(s.ranges, ref.ranges)
    assert not any(_switches(s.meta).values())
    default = read_scanset(_sim(tmp_path, "default"))
    assert _switches(default.meta) == _on(Realism())
    assert default.ranges.shape != s.ranges.shape or not np.array_equal(default.ranges, s.ranges)


def test_without_switches_the_named_parts_off(tmp_path: Path) -> None:
    s = read_scanset(_sim(tmp_path, "w", "--without", "people, clutter"))
    assert _switches(s.meta) == _on(Realism().without("people", "clutter"))
    ref = simulate_building(
        "fr52", n_runs=1, laser="intel", scale=0.05,
        realism=Realism().without("people", "clutter"),
    )  # fmt: skip
    np.testing.assert_array_equal(s.ranges, ref.ranges)
    every = read_scanset(_sim(tmp_path, "all", "--realism", "all", "--without", "people"))
    assert _switches(every.meta) == _on(Realism.all().without("people"))


def test_corridor_turns_sets_the_realism_rate(tmp_path: Path) -> None:
    s = read_scanset(_sim(tmp_path, "turns", "--corridor-turns", "0.4"))
    real = replace(Realism(), corridor_turns_per_m=0.4)
    ref = simulate_building("fr52", n_runs=1, laser="intel", scale=0.05, realism=real)
    np.testing.assert_array_equal(s.ranges, ref.ranges)
    assert s.meta["realism"]["corridor_turns_per_m"] == 0.4
    off = read_scanset(_sim(tmp_path, "off", "--corridor-turns", "0"))
    assert off.meta["realism"]["corridor_turns_per_m"] == 0.0
    assert len(off) < len(s)  # the turns are scans of their own


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--without", "people,furniture"], "furniture"),
        (["--realism", "some"], "default, none, all"),
        (["--realism", "none", "--without", "people"], "every part off already"),
        (["--corridor-turns", "-0.5"], "--corridor-turns"),
    ],
)
def test_bad_realism_options_name_the_valid_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture, args: list[str], needle: str
) -> None:
    code = main(["simulate", "--building", "fr52", "-o", str(tmp_path), *args])
    assert code == 2
    err = " ".join(capsys.readouterr().err.split())
    assert needle in err
    if "furniture" in args[-1]:
        assert all(p in err for p in REALISM_PARTS)
    assert not list(tmp_path.glob("*.npz"))


def test_help_shows_the_switch(capsys: pytest.CaptureFixture) -> None:
    assert main(["simulate", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--realism" in text and "--without" in text and "--without people,clutter" in text


def test_open_halls_switches_the_part_on(tmp_path: Path) -> None:
    out = tmp_path / "open"
    args = ["simulate", "--building", "fr101", "--scale", "0.1", "--runs", "1", "--sensor",
            "intel", "--open-halls", "-o", str(out)]  # fmt: skip
    assert main(args) == 0
    s = read_scanset(out / "hall-0.npz")
    assert _switches(s.meta) == _on(Realism(open_halls=True))
    ref = simulate_building(
        "fr101", n_runs=1, laser="intel", scale=0.1, realism=Realism(open_halls=True)
    )
    np.testing.assert_array_equal(s.ranges, ref.ranges)


def test_corridor_corners_switches_the_part_on(tmp_path: Path) -> None:
    out = tmp_path / "corners"
    args = ["simulate", "--building", "fr52", "--scale", "0.1", "--runs", "1", "--sensor",
            "intel", "--corridor-corners", "-o", str(out)]  # fmt: skip
    assert main(args) == 0
    s = read_scanset(next(out.glob("*.npz")))
    assert _switches(s.meta) == _on(Realism(corridor_corners=True))
    ref = simulate_building(
        "fr52", n_runs=1, laser="intel", scale=0.1, realism=Realism(corridor_corners=True)
    )
    np.testing.assert_array_equal(s.ranges, ref.ranges)
    plain = simulate_building("fr52", n_runs=1, laser="intel", scale=0.1)
    assert plain.ranges.shape != s.ranges.shape or not np.array_equal(plain.ranges, s.ranges)
