"""The current results page: measured tables kept as JSON records, rendered as one markdown page.

Every figure placelab's README and docs quote comes from a :class:`ResultTable`. A table is
either written by a benchmark script (``--record FILE``, through :func:`write_result_tables`) or
read from the ``results.json`` of an experiment report (``placelab evaluate`` / ``placelab
demo``), and :func:`render_results_page` turns a list of them into the page
(``placelab results SOURCES... -o docs/results.md``). :func:`figure` looks one cell up by its key
``TABLE/ROW/COLUMN``, so a test can hold every figure a document quotes equal to its source.

Cells are kept as the strings the page shows (``"51.2"``, ``"70 / 83 / 4"``), so a quoted figure
and its source compare exactly, with the rounding they were printed with.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from placelab.evaluation.errors import EvaluationError

#: Format marker of a file of result tables written by :func:`write_result_tables`.
RESULTS_FORMAT = "placelab-results/1"

#: A README or docs figure tied to its source: ``51.2<!-- r:TABLE/ROW/COLUMN -->``; the value
#: is a number or ``MEAN ± SD`` (a cell of mean and spread over picks or seeds).
FIGURE_MARK = re.compile(
    r"(?P<value>[-+]?\d+(?:\.\d+)?(?: ± \d+(?:\.\d+)?)?)\**\s*<!--\s*r:(?P<key>[^>]+?)\s*-->"
)


@dataclass(frozen=True)
class ResultRow:
    """One row of a result table.

    Attributes
    ----------
    key : str
        The row's name in figure keys (no ``/``), e.g. ``"intel"`` or ``"FR79:dbmm-learned"``.
    cells : tuple of str
        One formatted cell per column of the table, as the page shows it.
    """

    key: str
    cells: tuple[str, ...]


@dataclass(frozen=True)
class ResultTable:
    """A measured table, with what produced it.

    Attributes
    ----------
    id : str
        Key of the table in figure keys (no ``/``).
    title : str
        Heading on the page.
    command : str
        The command that printed the figures (a benchmark script or ``placelab evaluate``).
    measured : str
        When and where: date, commit, machine and load, as one line.
    columns : tuple of str
        Column headings; the first column is the row key's heading.
    rows : tuple of ResultRow
        The rows; each has ``len(columns) - 1`` cells.
    notes : str
        Markdown shown under the table (what the figures mean, why a method loses).
    """

    id: str
    title: str
    command: str
    measured: str
    columns: tuple[str, ...]
    rows: tuple[ResultRow, ...]
    notes: str = ""
    _index: dict[str, ResultRow] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.id or "/" in self.id:
            raise EvaluationError(f"result table id {self.id!r}: expected a name without '/'")
        index: dict[str, ResultRow] = {}
        for row in self.rows:
            if len(row.cells) != len(self.columns) - 1:
                raise EvaluationError(
                    f"result table {self.id!r}, row {row.key!r}: {len(row.cells)} cells for "
                    f"{len(self.columns) - 1} value columns {list(self.columns[1:])}"
                )
            if "/" in row.key or row.key in index:
                raise EvaluationError(
                    f"result table {self.id!r}: row key {row.key!r} contains '/' or is repeated"
                )
            index[row.key] = row
        object.__setattr__(self, "_index", index)

    def cell(self, row: str, column: str) -> str:
        """The cell of ``row`` (its key) and ``column`` (its heading)."""
        if row not in self._index:
            raise EvaluationError(
                f"result table {self.id!r}: no row {row!r}; rows are {list(self._index)}"
            )
        if column not in self.columns[1:]:
            raise EvaluationError(
                f"result table {self.id!r}: no column {column!r}; columns are "
                f"{list(self.columns[1:])}"
            )
        return self._index[row].cells[self.columns.index(column) - 1]

    def to_dict(self) -> dict[str, Any]:
        """JSON form (as :func:`write_result_tables` stores it)."""
        return {
            "id": self.id,
            "title": self.title,
            "command": self.command,
            "measured": self.measured,
            "columns": list(self.columns),
            "rows": [{"key": r.key, "cells": list(r.cells)} for r in self.rows],
            "notes": self.notes,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, where: str = "") -> ResultTable:
        """The inverse of :meth:`to_dict`; ``where`` names the file in errors."""
        try:
            return cls(
                id=str(d["id"]),
                title=str(d["title"]),
                command=str(d["command"]),
                measured=str(d["measured"]),
                columns=tuple(str(c) for c in d["columns"]),
                rows=tuple(
                    ResultRow(str(r["key"]), tuple(str(c) for c in r["cells"])) for r in d["rows"]
                ),
                notes=str(d.get("notes", "")),
            )
        except (KeyError, TypeError) as exc:
            raise EvaluationError(
                f"{where}: a result table needs id, title, command, measured, columns and rows "
                f"(each row a key and cells); missing or malformed: {exc}"
            ) from None


def fmt(value: float | None, digits: int = 1) -> str:
    """A percentage or a measure as the page prints it (``"-"`` for a missing value)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}"


def write_result_tables(path: str | Path, tables: Sequence[ResultTable]) -> Path:
    """Write ``tables`` to ``path`` as JSON (the format :func:`read_result_tables` reads).

    Parameters
    ----------
    path : str or Path
        The JSON file (its folder is created if needed).
    tables : sequence of ResultTable
        The tables, in order.

    Returns
    -------
    Path
        ``path``.
    """
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    js = {"format": RESULTS_FORMAT, "tables": [t.to_dict() for t in tables]}
    out.write_text(json.dumps(js, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    return out


def read_result_tables(path: str | Path) -> list[ResultTable]:
    """The tables of ``path``: a file of :func:`write_result_tables`, or an experiment
    report's ``results.json`` (or its folder), whose tables become one result table each
    (:func:`tables_from_report`).

    Parameters
    ----------
    path : str or Path
        The file, or a report's folder.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "results.json"
    try:
        js = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise EvaluationError(
            f"{p}: no such file (expected result tables or results.json)"
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise EvaluationError(f"{p}: not readable as JSON ({exc})") from None
    if isinstance(js, dict) and js.get("format") == RESULTS_FORMAT:
        return [ResultTable.from_dict(t, where=str(p)) for t in js.get("tables", [])]
    if isinstance(js, dict) and "experiments" in js:
        return tables_from_report(js, source=str(p))
    raise EvaluationError(
        f"{p}: neither result tables (format {RESULTS_FORMAT!r}) nor an experiment report's "
        "results.json (key 'experiments')"
    )


def tables_from_report(js: Mapping[str, Any], *, source: str = "") -> list[ResultTable]:
    """One result table per table of an experiment report's ``results.json``: a row per
    split and method, columns F-bar, accuracy and each class's recall (means over the
    repetitions, percent)."""
    tables = []
    created = str(js.get("created", ""))
    version = str(js.get("placelab_version", ""))
    command = " ".join(js.get("command") or []) or f"placelab evaluate (see {source})"
    for exp in js.get("experiments", []):
        for t in exp.get("tables", []):
            classes: list[str] = []
            for c in t.get("cells", []):
                for name in c["metrics"].get("class_names", []):
                    if name not in classes:
                        classes.append(name)
            rows = []
            for c in t.get("cells", []):
                m = c["metrics"]
                recall = [m["per_class"].get(k, {}).get("recall", {}).get("mean") for k in classes]
                rows.append(
                    ResultRow(
                        f"{c['split']}:{c['method']}".replace("/", "-"),
                        (
                            fmt(m["f_bar"]["mean"]),
                            fmt(m["accuracy"]["mean"]),
                            *(fmt(r) for r in recall),
                        ),
                    )
                )
            tables.append(
                ResultTable(
                    id=f"{exp['name']}.{t['id']}",
                    title=f"{exp.get('title', exp['name'])}: {t.get('title', t['id'])}",
                    command=command,
                    measured=f"{created}, placelab {version}",
                    columns=(
                        "split:method",
                        "F-bar",
                        "accuracy",
                        *(f"recall {k}" for k in classes),
                    ),
                    rows=tuple(rows),
                )
            )
    return tables


def figure(tables: Iterable[ResultTable], key: str) -> str:
    """The cell named by ``key`` = ``TABLE/ROW/COLUMN`` among ``tables``.

    Parameters
    ----------
    tables : iterable of ResultTable
        The tables to look in.
    key : str
        ``TABLE/ROW/COLUMN``: a table's id, a row's key and a column's name.
    """
    parts = key.split("/")
    if len(parts) != 3:
        raise EvaluationError(f"figure key {key!r}: expected TABLE/ROW/COLUMN")
    table_id, row, column = parts
    for t in tables:
        if t.id == table_id:
            return t.cell(row, column)
    raise EvaluationError(f"figure key {key!r}: no table {table_id!r}")


def quoted_figures(text: str) -> list[tuple[int, str, str]]:
    """``(line, value, key)`` of every figure of ``text`` marked ``VALUE<!-- r:KEY -->``.

    Parameters
    ----------
    text : str
        Markdown (the README); lines are 1-based.
    """
    return [
        (text.count("\n", 0, m.start()) + 1, m.group("value"), m.group("key"))
        for m in FIGURE_MARK.finditer(text)
    ]


def _cell_markdown(cell: str) -> str:
    return cell.replace("|", "\\|")


def render_results_page(tables: Sequence[ResultTable], *, preamble: str = "") -> str:
    """The markdown page of ``tables``, in their order, under ``preamble``.

    Parameters
    ----------
    tables : sequence of ResultTable
        The tables, in the page's order.
    preamble : str
        Markdown placed above the tables (``""``: none).
    """
    lines = [preamble.rstrip(), ""] if preamble.strip() else []
    lines += [
        "<!-- Generated by `placelab results`: edit the sources (docs/results/*.json, the "
        "preamble), not this page. -->",
        "",
    ]
    for t in tables:
        lines += [
            f"## {t.title}",
            "",
            f"`{t.id}`. Command: `{t.command}`. Measured: {t.measured}.",
            "",
        ]
        lines.append("| " + " | ".join(_cell_markdown(c) for c in t.columns) + " |")
        lines.append("|" + "|".join(["---"] + ["---:"] * (len(t.columns) - 1)) + "|")
        for r in t.rows:
            lines.append("| " + " | ".join(_cell_markdown(c) for c in (r.key, *r.cells)) + " |")
        lines.append("")
        if t.notes.strip():
            lines += [t.notes.strip(), ""]
    return "\n".join(lines).rstrip() + "\n"


def build_results_page(
    sources: Sequence[str | Path], *, preamble: str | Path | None = None
) -> tuple[str, list[ResultTable]]:
    """Read every source (files of result tables, report ``results.json`` files or their
    folders) and render the page.

    Parameters
    ----------
    sources : sequence of str or Path
        Files of result tables, report ``results.json`` files or their folders; a folder
        without ``results.json`` contributes its ``*.json`` files in name order.
    preamble : str or Path or None
        A markdown file placed above the tables.

    Returns
    -------
    page : str
        The markdown page.
    tables : list of ResultTable
        The tables it shows.
    """
    tables: list[ResultTable] = []
    for src in sources:
        p = Path(src)
        if p.is_dir() and not (p / "results.json").is_file():
            files = sorted(p.glob("*.json"))
            if not files:
                raise EvaluationError(f"{p}: a folder without results.json or *.json files")
        else:
            files = [p]
        for f in files:
            tables.extend(read_result_tables(f))
    seen: set[str] = set()
    for t in tables:
        if t.id in seen:
            raise EvaluationError(f"result table {t.id!r} comes from two sources")
        seen.add(t.id)
    text = Path(preamble).read_text(encoding="utf-8") if preamble is not None else ""
    return render_results_page(tables, preamble=text), tables
