"""Beam layouts of CARMEN scans: the ``layout`` option, the lines' own angles, ``PARAM``
lines, else the defaults by beam count.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from placelab.io.carmen.lines import TWO_PI, Scan
from placelab.io.errors import InputError
from placelab.scan import BeamLayout, ScanError

#: Beam count -> (angle of beam 0, step), degrees, for old-format lines without a layout.
DEFAULT_LAYOUTS: dict[int, tuple[float, float]] = {
    360: (-90.0, 0.5),
    361: (-90.0, 0.5),
    180: (-90.0, 1.0),
    181: (-90.0, 1.0),
}


_LASER_PARAM = re.compile(r"^laser_(front|rear)_?laser_(resolution|fov|flipped)$")


def parse_layout(spec: str | BeamLayout | tuple[float, float] | None, n_beams: int) -> BeamLayout:
    """A beam layout from a user option: ``"START:STEP"`` in degrees (e.g. ``"-90:0.5"``), a
    ``(start_deg, step_deg)`` pair or a :class:`BeamLayout` (its beam count must be ``n_beams``).
    """
    if isinstance(spec, BeamLayout):
        if spec.n_beams != n_beams:
            raise InputError(f"layout option has {spec.n_beams} beams but the scans have {n_beams}")
        return spec
    if isinstance(spec, str):
        parts = spec.replace(",", ":").split(":")
        try:
            start, step = (float(v) for v in parts)
        except ValueError:
            raise InputError(
                f"layout option {spec!r}: expected 'START:STEP' in degrees, e.g. '-90:0.5'"
            ) from None
    elif spec is not None:
        start, step = (float(v) for v in spec)
    else:
        raise InputError("no layout given")
    try:
        return BeamLayout.from_degrees(start, step, n_beams)
    except ScanError as exc:
        raise InputError(f"layout option {spec!r} for {n_beams} beams: {exc}") from None


def resolve_layout(
    scan: Scan,
    side: str,
    option: str | BeamLayout | tuple[float, float] | None,
    params: dict[str, str],
    path: Path,
) -> tuple[BeamLayout, str]:
    n = scan.ranges.shape[0]
    if option is not None:
        try:
            return parse_layout(option, n), "option"
        except InputError as exc:
            raise InputError(exc.reason, path=path) from None
    if scan.start is not None and scan.step is not None:
        return BeamLayout(scan.start, scan.step, n), "line"
    res = _param(params, side, "resolution")
    if res is not None:
        fov = _param(params, side, "fov")
        if fov is None:
            fov = 180.0
        elif fov <= TWO_PI + 1e-6:  # some logs give the fov in radians
            fov = math.degrees(fov)
        if res > 0 and n * res <= 360.0 + 1e-6:
            return BeamLayout.from_degrees(-fov / 2.0, res, n), "PARAM"
    if n in DEFAULT_LAYOUTS:
        start, step = DEFAULT_LAYOUTS[n]
        return BeamLayout.from_degrees(start, step, n), "default"
    raise InputError(
        f"{scan.tag} scans of {n} beams: the angular layout is not in the log (no usable PARAM "
        f"laser_{side}_laser_resolution) and there is no default for {n} beams (defaults: "
        f"{sorted(DEFAULT_LAYOUTS)}); give the layout as 'START:STEP' in degrees (--layout)",
        path=path,
        line=scan.line,
    )


def _param(params: dict[str, str], side: str, what: str) -> float | None:
    for key, value in params.items():
        m = _LASER_PARAM.match(key)
        if m and m.group(1) == side and m.group(2) == what:
            try:
                v = float(value)
            except ValueError:
                return None
            return v if math.isfinite(v) else None
    return None
