"""The registry of the experiment protocols: ``protocol`` name in a table -> the protocol.

Each protocol module (:mod:`placelab.evaluation.protocols`) registers its protocols here when
it is imported; the experiment schema reads the declared rules of a table's protocol (does it
need ``[train_data]``, does it take ablation variants, which figures of its own it draws)
without importing any protocol, and the runner and the report call the protocol itself. A
new protocol is one module with one registered class; nothing else switches on its name.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, Protocol

from placelab.evaluation.errors import EvaluationError


class ProtocolRules(Protocol):
    """What the experiment schema needs to know about a protocol (see
    :class:`placelab.evaluation.protocols.ScanProtocol` for the full interface)."""

    #: the value of ``protocol = "..."`` in a ``[[tables]]`` entry
    name: ClassVar[str]
    #: one sentence for the report: which scans train, which test
    text: ClassVar[str]
    #: figure names of ``figures = [...]`` the protocol draws itself (beyond the common ones)
    figures: ClassVar[tuple[str, ...]]
    #: a table of the protocol needs a ``[train_data]`` section (or variants with their own)
    needs_train_data: ClassVar[bool]
    #: a table of the protocol may list ``variants``, ``tests`` and ``domain_score``
    takes_variants: ClassVar[bool]

    def check_features(self, features: Mapping[str, Any], where: str) -> None:
        """Raise an :class:`EvaluationError` naming ``where`` when the experiment's
        ``[features]`` do not suit the protocol (its records' feature configuration)."""


#: Registered protocols by name, in the order their modules registered them.
PROTOCOLS: dict[str, ProtocolRules] = {}


def protocol_rules(name: str, where: str = "protocol") -> ProtocolRules:
    """The registered protocol ``name`` (an error naming ``where`` and the known names)."""
    try:
        return PROTOCOLS[name]
    except KeyError:
        raise EvaluationError(f"{where}: {name!r}; expected one of {list(PROTOCOLS)}") from None
