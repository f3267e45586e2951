"""The README's library examples run as written.

Every fenced ``python`` block of README.md is executed verbatim, in order, in one namespace
(a reader runs them one after the other, so a later block may use what an earlier one made),
in a temporary working directory so that a block that writes files leaves nothing behind. A
block that raises, or a README without any Python example, fails the test.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
_BLOCK = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)


def python_blocks(text: str) -> list[tuple[int, str]]:
    """``(line number of the opening fence, code)`` of every fenced ``python`` block."""
    return [(text.count("\n", 0, m.start()) + 1, m.group(1)) for m in _BLOCK.finditer(text)]


BLOCKS = python_blocks(README.read_text(encoding="utf-8"))


def test_readme_has_a_python_example() -> None:
    assert BLOCKS, f"no ```python block in {README}"


def test_block_extraction() -> None:
    text = "intro\n```python\nx = 1\n```\n```bash\nls\n```\n\n```python\ny = 2\n```\n"
    assert python_blocks(text) == [(2, "x = 1\n"), (9, "y = 2\n")]


def test_readme_examples_run_in_order(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "__readme__"}
    for line, code in BLOCKS:
        namespace.pop("proba", None)
        exec(compile(code, f"README.md:{line}", "exec"), namespace)
        # Each example ends with class posteriors: one row per test scan, each a distribution.
        proba = namespace.get("proba")
        assert proba is not None, f"README.md:{line}: the example computes no 'proba'"
        p = np.asarray(proba)
        assert p.ndim == 2 and p.shape[0] > 0
        assert np.all(np.isfinite(p))
        np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-6)
