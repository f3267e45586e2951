"""The typer application behind the ``placelab`` console script.

Commands are defined one per module (``*_cmd.py``) and registered here, so that each can grow
without touching the others. Errors that placelab raises on purpose (:class:`PlacelabError`)
become a one-line message on stderr and exit code 2; anything else is a bug and keeps its
traceback.
"""

from __future__ import annotations

import sys

import typer

from placelab._version import __version__
from placelab.cli import (
    classify_cmd,
    demo_cmd,
    evaluate_cmd,
    features_cmd,
    gap_cmd,
    info_cmd,
    label_cmd,
    map_cmd,
    mapbuild_cmd,
    models_cmd,
    results_cmd,
    rgbd_cmd,
    score_cmd,
    segment_cmd,
    simulate_cmd,
    train_cmd,
)
from placelab.cli._common import err
from placelab.exceptions import PlacelabError

app = typer.Typer(
    name="placelab",
    help="Semantic place classification (corridor, room, doorway, ...) from 2D laser scans.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"placelab {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """placelab: what kind of place is the robot in?"""


app.command("info", epilog=info_cmd.EPILOG)(info_cmd.info)
app.command("features", epilog=features_cmd.EPILOG)(features_cmd.features)
app.command("simulate", epilog=simulate_cmd.EPILOG)(simulate_cmd.simulate)
app.command("demo", epilog=demo_cmd.EPILOG)(demo_cmd.demo)
app.command("evaluate", epilog=evaluate_cmd.EPILOG)(evaluate_cmd.evaluate)
app.command("train", epilog=train_cmd.EPILOG)(train_cmd.train)
app.command("classify", epilog=classify_cmd.EPILOG)(classify_cmd.classify)
app.command("score", epilog=score_cmd.EPILOG)(score_cmd.score)
app.command("map", epilog=map_cmd.EPILOG)(map_cmd.map_)
app.command("gap", epilog=gap_cmd.EPILOG)(gap_cmd.gap)
app.command("results", epilog=results_cmd.EPILOG)(results_cmd.results)
app.command("segment", epilog=segment_cmd.EPILOG)(segment_cmd.segment)
app.command("mapbuild", epilog=mapbuild_cmd.EPILOG)(mapbuild_cmd.mapbuild_)
app.command("label", epilog=label_cmd.EPILOG)(label_cmd.label)
app.command("models", epilog=models_cmd.EPILOG)(models_cmd.models)
app.add_typer(rgbd_cmd.app, name="rgbd")


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point; returns the exit code (0 ok, 2 bad input or usage).

    Placelab's own errors become one line on stderr instead of a traceback; anything else is a
    bug and keeps its traceback.

    Parameters
    ----------
    argv : list of str or None, default=None
        The arguments after the program name (None: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code.
    """
    try:
        app(args=argv, prog_name="placelab", standalone_mode=True)
    except SystemExit as exc:  # click exits after --help, usage errors and normal completion
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except PlacelabError as exc:
        err.print(f"error: {exc}", markup=False, highlight=False)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
