"""One docstring style, numpydoc (as scikit-learn), in the packages converted to it.

Three checks: no docstring of these packages has a Google-style section (``Args:``,
``Returns:``, ...); every entry of a ``Parameters`` / ``Attributes`` section is a
``name : type`` line (its description indented under it); and every public function or class
they export that takes parameters has a numpydoc ``Parameters`` section naming each of them
(``Attributes`` for a dataclass, whose fields are its parameters). Exceptions, enums and
protocols are left out.

``cli`` exports only the app and its entry point, so there the check also covers the public
names of each of its modules (the helpers the commands share: ``_inputs``, ``_common``, ...),
except the functions registered as typer commands: a command's docstring is its ``--help``
text and its parameters take their help from ``typer.Option(help=...)``, so a numpydoc section
there would be printed by ``--help``; those docstrings must have no section at all.
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import placelab

PACKAGES = (
    "scan", "io", "sim", "features", "models", "classifier", "evaluation", "mapping", "cli",
    "ros", "viz",
)  # fmt: skip
SRC = Path(placelab.__file__).parent

GOOGLE = re.compile(
    r"^\s*(Args|Arguments|Returns|Yields|Raises|Attributes|Examples?|Notes?|Parameters)"
    r"( \([^)]*\))?:\s*$",
    re.M,
)
SECTION = re.compile(r"^(\w[\w ]*)\n-{3,}\n", re.M)
#: One numpydoc entry line: ``name``, ``a, b`` or ``**kwargs``, then optionally `` : type``.
ENTRY = re.compile(r"^\*{0,2}\w+(, \*{0,2}\w+)*( : .+)?$")


def _files() -> list[Path]:
    out: list[Path] = []
    for pkg in PACKAGES:
        path = SRC / pkg
        out += sorted(path.rglob("*.py")) if path.is_dir() else [SRC / f"{pkg}.py"]
    return out


def _docstrings(path: Path) -> list[tuple[str, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node)
            if doc:
                out.append((getattr(node, "name", path.name), doc))
    return out


def test_no_google_style_sections() -> None:
    found = [
        f"{path.relative_to(SRC)}: {name}: {m.group(0).strip()}"
        for path in _files()
        for name, doc in _docstrings(path)
        for m in GOOGLE.finditer(doc)
    ]
    assert not found, "Google-style sections (use numpydoc):\n" + "\n".join(found)


def _sections(doc: str) -> dict[str, str]:
    """``{title: body}`` of the numpydoc sections of a docstring."""
    heads = list(SECTION.finditer(doc))
    return {
        m.group(1).strip(): doc[m.end() : heads[k + 1].start() if k + 1 < len(heads) else None]
        for k, m in enumerate(heads)
    }


def _entries(body: str) -> list[str]:
    """The entry lines of a Parameters/Attributes section (its least indented lines)."""
    lines = [line for line in body.splitlines() if line.strip()]
    if not lines:
        return []
    ind = min(len(line) - len(line.lstrip()) for line in lines)
    return [line.strip() for line in lines if len(line) - len(line.lstrip()) == ind]


def _documented(body: str) -> set[str]:
    """The names a Parameters/Attributes section documents."""
    names: set[str] = set()
    for line in _entries(body):
        head = line.split(" : ")[0]
        names.update(n.strip().lstrip("*") for n in head.split(","))
    return names


def test_section_entries_are_names() -> None:
    # a description line at its entry's indentation would be read as more parameter names
    bad = [
        f"{path.relative_to(SRC)}: {name}: {title}: {line!r}"
        for path in _files()
        for name, doc in _docstrings(path)
        for title, body in _sections(doc).items()
        if title in ("Parameters", "Attributes")
        for line in _entries(body)
        if not ENTRY.match(line)
    ]
    assert not bad, "entries that are not `name : type` (indent the description):\n" + "\n".join(
        bad
    )


def _typer_commands() -> list[object]:
    """The functions the ``placelab`` typer app registers: commands and group callbacks."""
    from placelab.cli.app import app

    found: list[object] = []
    apps = [app]
    while apps:
        typer_app = apps.pop()
        if typer_app.registered_callback is not None:
            found.append(typer_app.registered_callback.callback)
        found += [c.callback for c in typer_app.registered_commands]
        apps += [g.typer_instance for g in typer_app.registered_groups]
    return found


def _names(pkg: str) -> list[tuple[str, object]]:
    """``(qualified name, object)`` of what ``pkg`` exports (for ``cli``: and its modules)."""
    mod = importlib.import_module(f"placelab.{pkg}")
    names = getattr(mod, "__all__", None) or [n for n in vars(mod) if not n.startswith("_")]
    out = [(f"placelab.{pkg}.{n}", getattr(mod, n)) for n in names]
    if pkg == "cli":
        for info in pkgutil.iter_modules(mod.__path__):
            sub = importlib.import_module(f"placelab.cli.{info.name}")
            out += [
                (f"{sub.__name__}.{n}", obj)
                for n, obj in vars(sub).items()
                if not n.startswith("_") and getattr(obj, "__module__", None) == sub.__name__
            ]
    return out


def _public() -> list[tuple[str, object]]:
    commands = _typer_commands()
    out: list[tuple[str, object]] = []
    seen: list[object] = []
    for pkg in PACKAGES:
        for name, obj in _names(pkg):
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not obj.__module__.startswith(f"placelab.{pkg}"):
                continue
            if inspect.isclass(obj) and (
                issubclass(obj, BaseException | enum.Enum) or getattr(obj, "_is_protocol", False)
            ):
                continue  # exceptions, enums and protocols take no documented parameters
            if any(obj is c for c in commands):
                continue  # a typer command: its docstring is its --help (see the module doc)
            if any(obj is s for s in seen):
                continue  # exported twice (``placelab.cli.main`` is ``placelab.cli.app.main``)
            seen.append(obj)
            out.append((name, obj))
    return out


def _missing(obj: object) -> list[str] | None:
    """Parameters of ``obj`` its docstring does not document (None: no section at all)."""
    target = obj.__init__ if inspect.isclass(obj) else obj  # type: ignore[misc]
    if inspect.isclass(obj) and target is object.__init__:
        return []
    params = [
        p.name
        for p in inspect.signature(target).parameters.values()
        if p.name not in ("self", "cls")
    ]
    if not params:
        return []
    sections = _sections(inspect.getdoc(obj) or "")
    body = sections.get("Parameters")
    if body is None and inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        body = sections.get("Attributes")
    if body is None:
        return None
    names = _documented(body)
    return [p for p in params if p not in names]


def test_public_callables_document_their_parameters() -> None:
    public = _public()
    assert len(public) > 50  # the packages' exports were found
    bad = []
    for name, obj in public:
        missing = _missing(obj)
        if missing is None:
            bad.append(f"{name}: no numpydoc Parameters section")
        elif missing:
            bad.append(f"{name}: parameters not documented: {missing}")
    assert not bad, "\n".join(bad)


def test_typer_commands_keep_plain_help_texts() -> None:
    """A command's docstring is what ``--help`` prints: no numpydoc (or Google) section."""
    commands = _typer_commands()
    assert len(commands) > 15  # the commands were found
    bad = [
        f"{getattr(c, '__module__', '?')}.{getattr(c, '__name__', '?')}: {m.group(0).strip()!r}"
        for c in commands
        for m in [
            *SECTION.finditer(inspect.getdoc(c) or ""),
            *GOOGLE.finditer(inspect.getdoc(c) or ""),
        ]
    ]
    assert not bad, "sections in a command's --help text:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    ("doc", "expected"),
    [
        ("Do.\n\nParameters\n----------\na, b : int\n    Two.\nc\n    Three.\n", {"a", "b", "c"}),
        ("Do it.\n\nArgs:\n    a: one.\n", None),
    ],
)
def test_the_check_reads_numpydoc_and_rejects_google(doc: str, expected: set[str] | None) -> None:
    body = _sections(doc).get("Parameters")
    assert (None if body is None else _documented(body)) == expected
    assert bool(GOOGLE.search(doc)) == (expected is None)


@pytest.mark.parametrize(
    ("line", "ok"),
    [("a, b : int", True), ("**params : Any", True), ("c", True), ("(counts of rows), so", False)],
)
def test_the_entry_check_tells_names_from_prose(line: str, ok: bool) -> None:
    assert bool(ENTRY.match(line)) == ok
