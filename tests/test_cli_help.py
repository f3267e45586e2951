"""The CLI explains itself: an example in every command's --help, flags without a value type,
messages that name options, and hints for near misses."""

from __future__ import annotations

from pathlib import Path

import pytest

from placelab.cli.app import app, main
from placelab.evaluation import (
    list_experiments,
    load_experiment,
)

COMMANDS = sorted(c.name for c in app.registered_commands if c.name) + sorted(
    f"{g.name} {c.name}" for g in app.registered_groups if g.typer_instance
    for c in g.typer_instance.registered_commands if c.name
)  # fmt: skip


@pytest.fixture(autouse=True)
def _consoles_follow_capsys(monkeypatch: pytest.MonkeyPatch) -> None:
    from placelab.cli import _common

    monkeypatch.setattr(_common.out, "_file", None)
    monkeypatch.setattr(_common.err, "_file", None)


def _flat(text: str) -> str:
    return " ".join(text.replace("│", " ").split())


def _help(cmd: str, capsys: pytest.CaptureFixture[str]) -> str:
    capsys.readouterr()
    assert main([*cmd.split(), "--help"]) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("cmd", COMMANDS)
def test_every_command_has_an_example_and_no_bool_metavar(
    cmd: str, capsys: pytest.CaptureFixture[str]
) -> None:
    text = _help(cmd, capsys)
    assert f"Example: placelab {cmd}" in _flat(text)
    assert "<bool>" not in text  # flags take no value


def test_the_command_list_is_complete() -> None:
    assert {"classify", "info", "score", "simulate", "train"} <= set(COMMANDS)
    assert {"rgbd simulate", "rgbd train", "rgbd classify"} <= set(COMMANDS)


def test_evaluate_list_describes_every_shipped_experiment(
    capsys: pytest.CaptureFixture[str],
) -> None:
    capsys.readouterr()
    assert main(["evaluate", "--list"]) == 0
    text = _flat(capsys.readouterr().out)
    assert "demo (built in" in text
    for name in list_experiments():
        exp = load_experiment(name)
        assert f"{name} ({name}.toml)" in text and exp.title in text
        assert " ".join(exp.description.split())[:60] in text


def test_simulate_help_says_what_scale_and_size_do_in_numbers(
    capsys: pytest.CaptureFixture[str],
) -> None:
    text = _flat(_help("simulate", capsys))
    # no scan counts: they are measured and change with the simulator
    assert "tours through the building" in text and "0.3: a partial tour" in text
    assert "0.5 to 4" in text and "~25 x 22 m" in text
    assert "VALUE=CLASS" in text
    assert "train uses every run" in text  # not "run 0 train, run 1 test"


def test_messages_name_options_not_parameters(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from PIL import Image

    img = tmp_path / "map.png"
    Image.new("L", (40, 30), 255).save(img)
    base = ["simulate", "-o", str(tmp_path / "out")]
    cases = [
        (["--map", str(img), "--labels", str(img), "--values", "77=room"], "--resolution 0.05"),
        (["--building", "compact", "--runs", "0"], "--runs"),
        (["--building", "compact", "--scale", "-1"], "--scale"),
        (["--building", "compact", "--size", "9"], "--size"),
    ]
    for args, want in cases:
        capsys.readouterr()
        assert main([*base, *args]) == 2
        msg = _flat(capsys.readouterr().err)
        assert want in msg and "resolution=" not in msg and "n_runs" not in msg


def test_values_with_a_colon_explains_the_value_class_form(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from PIL import Image

    img = tmp_path / "map.png"
    Image.new("L", (40, 30), 255).save(img)
    capsys.readouterr()
    assert main(["simulate", "--map", str(img), "--labels", str(img), "--resolution", "0.05",
                 "--values", "77:room", "-o", str(tmp_path / "o")]) == 2  # fmt: skip
    msg = _flat(capsys.readouterr().err)
    assert "VALUE=CLASS" in msg and "77=room" in msg


def test_classify_range_cap_explains_that_the_cap_is_in_the_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    capsys.readouterr()
    code = main(["classify", str(tmp_path / "x.npz"), "-m", str(tmp_path / "m.skops"),
                 "--range-cap", "10"])  # fmt: skip
    assert code == 2
    msg = _flat(capsys.readouterr().err)
    assert "stored in the model" in msg and "--range-max is something else" in msg
    assert "--range-cap" not in _help("classify", capsys)  # hidden: not a classify option


def test_a_near_miss_option_suggests_the_real_one(capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert main(["train", "x", "-o", "m.skops", "--range-capp", "3"]) == 2
    msg = _flat(capsys.readouterr().err)
    # click's wording differs between versions: "(Possible options: --range-cap, ...)" or
    # "(Did you mean one of: '--range-cap', ...?)"
    assert "Possible options" in msg or "Did you mean" in msg
    assert "--range-cap" in msg and "--range-max" in msg
