"""CARMEN text logs (plain or gzipped) -> :class:`~placelab.scan.ScanSet`.

Messages read (one per line; ``#`` lines are comments; other message types such as ``NEFF``,
``SYNC``, ``TRUEPOS`` or ``RAWLASER3/4`` are counted in ``meta["ignored"]`` and otherwise left
alone):

``FLASER`` / ``RLASER`` (old format, front / rear laser)
    ``n r_1..r_n x y theta odom_x odom_y odom_theta timestamp host logger_timestamp``
    (``n + 11`` fields with the tag). The beam angles are not in the line: they come from the
    ``layout`` option, else from ``PARAM laser_{front,rear}_laser_resolution`` (degrees) and
    ``..._fov`` (degrees, or radians when <= 2 pi; default 180 deg), beam 0 at ``-fov / 2``,
    else from the defaults of :data:`DEFAULT_LAYOUTS` (SICK LMS). Pose = ``x y theta``.
``ROBOTLASER1`` / ``ROBOTLASER2`` (front / rear)
    ``laser_type start_angle fov angular_res max_range accuracy remission_mode n r_1..r_n m
    rem_1..rem_m laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv forward_safety
    side_safety turn_axis timestamp host logger_timestamp``; the counts ``n`` and ``m`` are
    read, not assumed (``24 + n + m`` fields). Layout from ``start_angle`` / ``angular_res``,
    range_max from ``max_range``, pose = the laser pose.
``RAWLASER1`` / ``RAWLASER2`` (front / rear)
    as ROBOTLASER up to the remissions, then ``timestamp host logger_timestamp``
    (``13 + n + m`` fields); no pose (ODOM is used). When a log has several kinds of lines for
    one laser, ROBOTLASER wins over FLASER/RLASER, which win over RAWLASER; the others are
    counted in ``meta["ignored"]``.
``ODOM``
    ``x y theta tv rv accel timestamp host logger_timestamp``: used (interpolated to scan
    times) only when the scans themselves carry no pose.
``VERTEX2`` / ``EDGE2`` (graph logs)
    ``VERTEX2 id x y theta``: when a log has vertices, the pose of its k-th laser line (0-based,
    counted per message type) is vertex ``k``.
``PARAM name value ...``
    laser parameters (resolution, fov, flipped) feed the layout; laser PARAMs go to
    ``meta["params"]``.

Rear scans are expressed in the robot frame (beam angles shifted by 180 deg). With
``laser="merge"`` every front scan is paired with the rear scan nearest in time (within
``merge_tolerance`` s, one-to-one) and the two become one 360-degree scan on the front's angular
grid (front beams win where both cover an angle, uncovered angles are NaN = invalid; the two
lasers' mounting offsets are ignored). Unpaired scans are left out and listed in
``meta["skipped"]``.

The file is read in blocks of 4 MB by a compiled tokenizer (:mod:`placelab.io._tokenize`)
that parses the numbers of many lines straight into arrays; only lines that fail a check go
through the exact per-line parsers below (which write the error messages). Lines longer than
:data:`MAX_LINE_BYTES` are bad records. :func:`iter_carmen_chunks` yields the same scans in
chunks, in memory that does not grow with the log.

Readings at or above range_max (81.91 m, the SICK max-range code, by default for the old format)
are invalid readings for the feature extractor, not errors. Old-format logs use other "no
return" codes too (81.83, 32.77, 51.1x, 50.0 m): with the default range_max the log's code is
found (:func:`find_max_range_code`) and its readings become ``+inf`` (REP 117 "no return"),
recorded in ``meta["max_range_code"]``.
"""

from placelab.io.carmen.blocks import MAX_LINE_BYTES
from placelab.io.carmen.codes import find_max_range_code
from placelab.io.carmen.layouts import DEFAULT_LAYOUTS, parse_layout
from placelab.io.carmen.lines import Laser
from placelab.io.carmen.plan import DEFAULT_RANGE_MAX
from placelab.io.carmen.reader import iter_carmen_chunks, read_carmen

__all__ = [
    "DEFAULT_LAYOUTS",
    "DEFAULT_RANGE_MAX",
    "MAX_LINE_BYTES",
    "Laser",
    "find_max_range_code",
    "iter_carmen_chunks",
    "parse_layout",
    "read_carmen",
]
