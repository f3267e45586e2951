"""The parameters of the feature extractor that must be recorded with every model."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from placelab.features.errors import FeatureError

#: Invalid-reading policies: what replaces NaN, +/-inf, ``<= range_min`` and ``>= range_max``.
#: ``"range_max"`` (the spec's default) puts them at the sensor's maximum range; ``"zero"``
#: puts them at the sensor (0 m), so their polygon vertices collapse onto the origin.
INVALID_POLICIES: tuple[str, ...] = ("range_max", "zero")

#: Range cap (m) of the horizon block (``FeatureConfig(horizon=True)``): the 50 features at a
#: fixed 5 m, whatever ``range_cap``, ``relative_cap`` and ``train_caps`` say. 5 m is the
#: clearance cues' horizon and ``placelab train``'s default cap, so at that cap the block
#: repeats the 50 features column for column.
HORIZON_CAP = 5.0


@dataclass(frozen=True)
class FeatureConfig:
    """How ranges are cleaned before the features are computed.

    Parameters
    ----------
    invalid_policy : str, default='range_max'
        One of :data:`INVALID_POLICIES`; default ``"range_max"`` (the spec's).
    range_cap : float or None, default=None
        After the policy, ranges above this value (m) are set to it; ``None`` = no
        cap. Lets a model trained on one sensor be applied to another maximum range.
    relative_cap : float or None, default=None
        After the policy, each scan's ranges above this many times the median of
        its own valid readings are set to that value, and so are its invalid readings
        under the ``"range_max"`` policy (then ``range_cap`` applies as well); ``None`` =
        off. A cap that follows the scan rather than the sensor, so the features do not
        hinge on the maximum range or on the few far readings a real log has (docs/
        features.md, "Range handling"). A scan without a valid reading is left to the
        policy and ``range_cap``.
    train_caps : tuple[float or None, ...], default=()
        Range caps (m, ``None`` = no cap) that the training rows of a model are
        computed at instead of ``range_cap``, one drawn per scan (seeded): an augmentation
        so that a model does not hinge on one cap; classifying uses ``range_cap``. Empty
        (the default) = off; extracting features ignores it.
    cues : bool, default=False
        Also compute the clearance cues of :mod:`placelab.features.clearance` (columns
        :data:`~placelab.features.CUE_NAMES` after the 50 features); they ignore the
        invalid policy and the range cap (a beam without a return is no end point).
    profile : bool, default=False
        Also compute the polar range profile of :mod:`placelab.features.profile`
        (columns :data:`~placelab.features.PROFILE_NAMES` after the cues, so it needs
        ``cues``; the scan encoder's input); it ignores the policy and the cap too.
    horizon : bool, default=False
        Also compute the 50 features once more at the fixed cap :data:`HORIZON_CAP` (5 m),
        under the same invalid policy but ignoring ``range_cap``, ``relative_cap`` and
        ``train_caps``: the last 50 columns (after the cues and the profile; needs ``cues``).
        A member that reads them (subset ``"HC"``) does not depend on the range choice of
        the model (docs/features.md, "Range handling").
    trail : bool, default=False
        Also compute the 50 features of the trail (:mod:`placelab.features.trail`: a full
        circle of the end points of the last :data:`~placelab.features.trail.TRAIL_M` metres
        of scans, placed by the poses) at the fixed cap :data:`HORIZON_CAP`, under the same
        invalid policy: 50 columns between the profile and the horizon block (needs
        ``horizon``, so the horizon block stays the last 50). A member that reads them
        (subset ``"HCT"``) sees the place behind and beside a front laser.
    """

    invalid_policy: str = "range_max"
    range_cap: float | None = None
    cues: bool = False
    profile: bool = False
    relative_cap: float | None = None
    train_caps: tuple[float | None, ...] = ()
    horizon: bool = False
    trail: bool = False

    def __post_init__(self) -> None:
        if self.invalid_policy not in INVALID_POLICIES:
            raise FeatureError(
                f"invalid_policy: got {self.invalid_policy!r}, expected one of "
                f"{list(INVALID_POLICIES)}"
            )
        if self.range_cap is not None:
            try:
                cap = float(self.range_cap)
            except (TypeError, ValueError):
                raise FeatureError(
                    f"range_cap: got {self.range_cap!r}, expected a number of metres or None"
                ) from None
            if not (math.isfinite(cap) and cap > 0.0):
                raise FeatureError(f"range_cap: got {cap!r} m, expected a finite value > 0")
            object.__setattr__(self, "range_cap", cap)
        if self.relative_cap is not None:
            try:
                k = float(self.relative_cap)
            except (TypeError, ValueError):
                raise FeatureError(
                    f"relative_cap: got {self.relative_cap!r}, expected a factor of the scan's "
                    f"median range or None"
                ) from None
            if not (math.isfinite(k) and k >= 1.0):
                raise FeatureError(f"relative_cap: got {k!r}, expected a finite factor >= 1")
            object.__setattr__(self, "relative_cap", k)
        object.__setattr__(self, "train_caps", _check_train_caps(self.train_caps))
        if not isinstance(self.cues, bool):
            raise FeatureError(f"cues: got {self.cues!r}, expected True or False")
        if not isinstance(self.profile, bool):
            raise FeatureError(f"profile: got {self.profile!r}, expected True or False")
        if self.profile and not self.cues:
            # the profile's columns follow the cues' (fixed subset indices "R")
            raise FeatureError("profile=True needs cues=True (its columns follow the cues)")
        if not isinstance(self.horizon, bool):
            raise FeatureError(f"horizon: got {self.horizon!r}, expected True or False")
        if self.horizon and not self.cues:
            # its members read it with the cues (subset "HC"), which sit before it
            raise FeatureError("horizon=True needs cues=True (its columns follow the cues)")
        if not isinstance(self.trail, bool):
            raise FeatureError(f"trail: got {self.trail!r}, expected True or False")
        if self.trail and not self.horizon:
            # its members read it with the horizon block and the cues (subset "HCT")
            raise FeatureError("trail=True needs horizon=True (its columns precede the horizon's)")

    @property
    def n_columns(self) -> int:
        """Columns of the feature matrix: 50, plus the cues when ``cues``, plus the profile
        when ``profile``, plus 50 when ``trail``, plus 50 when ``horizon``."""
        from placelab.features.clearance import N_CUES
        from placelab.features.names import N_FEATURES
        from placelab.features.profile import N_PROFILE

        return (
            N_FEATURES
            + (N_CUES if self.cues else 0)
            + (N_PROFILE if self.profile else 0)
            + (N_FEATURES if self.trail else 0)
            + (N_FEATURES if self.horizon else 0)
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form, stored with every model and feature file (``profile``,
        ``relative_cap`` and ``train_caps`` only when set, so a configuration without them
        reads as before; ``horizon`` and ``trail`` likewise)."""
        d: dict[str, Any] = {
            "invalid_policy": self.invalid_policy,
            "range_cap": self.range_cap,
            "cues": self.cues,
        }
        if self.profile:
            d["profile"] = True
        if self.relative_cap is not None:
            d["relative_cap"] = self.relative_cap
        if self.train_caps:
            d["train_caps"] = list(self.train_caps)
        if self.horizon:
            d["horizon"] = True
        if self.trail:
            d["trail"] = True
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None) -> FeatureConfig:
        """Inverse of :meth:`to_dict`; missing keys take their defaults, unknown keys are errors."""
        if d is None:
            return cls()
        if not isinstance(d, Mapping):
            raise FeatureError(f"feature config: expected a mapping, got {type(d).__name__}")
        keys = {
            "invalid_policy", "range_cap", "cues", "profile", "relative_cap", "train_caps",
            "horizon", "trail",
        }  # fmt: skip
        unknown = set(d) - keys
        if unknown:
            raise FeatureError(
                f"feature config: unknown keys {sorted(unknown)}; expected 'invalid_policy', "
                f"'range_cap', 'cues', 'profile', 'relative_cap', 'train_caps', 'horizon' and "
                f"'trail'"
            )
        return cls(
            invalid_policy=d.get("invalid_policy", "range_max"), range_cap=d.get("range_cap"),
            cues=d.get("cues", False), profile=d.get("profile", False),
            relative_cap=d.get("relative_cap"), train_caps=tuple(d.get("train_caps", ())),
            horizon=d.get("horizon", False), trail=d.get("trail", False),
        )  # fmt: skip

    def describe(self) -> str:
        cap = "none" if self.range_cap is None else f"{self.range_cap:g} m"
        rel = "" if self.relative_cap is None else f" and {self.relative_cap:g} x the scan's median"
        aug = ""
        if self.train_caps:
            caps = ", ".join("none" if c is None else f"{c:g}" for c in self.train_caps)
            aug = f" (trained on rows at caps {caps} m)"
        cues = ", clearance cues" if self.cues else ""
        profile = ", range profile" if self.profile else ""
        trail = ", trail" if self.trail else ""
        return (
            f"invalid readings -> {self.invalid_policy}, range cap {cap}{rel}{aug}{cues}{profile}"
            f"{trail}"
        )


def _check_train_caps(caps: Any) -> tuple[float | None, ...]:
    """``train_caps`` as a tuple of caps > 0 (m) or None, or a :class:`FeatureError`."""
    if isinstance(caps, (str, bytes)) or not hasattr(caps, "__iter__"):
        raise FeatureError(f"train_caps: got {caps!r}, expected a sequence of metres or None")
    out: list[float | None] = []
    for c in caps:
        if c is None:
            out.append(None)
            continue
        try:
            v = float(c)
        except (TypeError, ValueError):
            raise FeatureError(f"train_caps: got {c!r}, expected metres or None") from None
        if not (math.isfinite(v) and v > 0.0):
            raise FeatureError(f"train_caps: got {v!r} m, expected a finite value > 0 or None")
        out.append(v)
    return tuple(out)
