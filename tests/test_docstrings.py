"""One docstring style, numpydoc (as scikit-learn), in the packages converted to it.

Two checks: no docstring of these packages has a Google-style section (``Args:``,
``Returns:``, ...), and every public function or class they export that takes parameters has
a numpydoc ``Parameters`` section naming each of them (``Attributes`` for a dataclass, whose
fields are its parameters). Exceptions, enums and protocols are left out.
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
import re
from pathlib import Path

import pytest

import placelab

PACKAGES = ("scan", "io", "sim", "features", "ros", "viz", "evaluation")
SRC = Path(placelab.__file__).parent

GOOGLE = re.compile(
    r"^\s*(Args|Arguments|Returns|Yields|Raises|Attributes|Examples?|Notes?|Parameters)"
    r"( \([^)]*\))?:\s*$",
    re.M,
)
SECTION = re.compile(r"^(\w[\w ]*)\n-{3,}\n", re.M)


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


def _documented(body: str) -> set[str]:
    """The names a Parameters/Attributes section documents (its least indented lines)."""
    lines = [line for line in body.splitlines() if line.strip()]
    if not lines:
        return set()
    ind = min(len(line) - len(line.lstrip()) for line in lines)
    names: set[str] = set()
    for line in lines:
        if len(line) - len(line.lstrip()) == ind:
            head = line.strip().split(" : ")[0]
            names.update(n.strip().lstrip("*") for n in head.split(","))
    return names


def _public() -> list[tuple[str, str, object]]:
    out = []
    for pkg in PACKAGES:
        mod = importlib.import_module(f"placelab.{pkg}")
        names = getattr(mod, "__all__", None) or [n for n in vars(mod) if not n.startswith("_")]
        for name in names:
            obj = getattr(mod, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not obj.__module__.startswith(f"placelab.{pkg}"):
                continue
            if inspect.isclass(obj) and (
                issubclass(obj, BaseException | enum.Enum) or getattr(obj, "_is_protocol", False)
            ):
                continue  # exceptions, enums and protocols take no documented parameters
            out.append((pkg, name, obj))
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
    for pkg, name, obj in public:
        missing = _missing(obj)
        if missing is None:
            bad.append(f"placelab.{pkg}.{name}: no numpydoc Parameters section")
        elif missing:
            bad.append(f"placelab.{pkg}.{name}: parameters not documented: {missing}")
    assert not bad, "\n".join(bad)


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
