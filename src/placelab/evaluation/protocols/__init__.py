"""The protocols of laser experiments as plug-ins of one runner.

A ``[[tables]]`` entry names its protocol (``protocol = "intra"``); the registry
(:data:`placelab.evaluation.registry.PROTOCOLS`) maps the name to a :class:`ScanProtocol`,
which gives the table's splits and whatever its report section adds. Importing this package
registers the built-in protocols:

- ``intra``, ``cross`` (:mod:`.runs`): the seed's Tables III-V over the runs of buildings;
- ``transfer`` (:mod:`.transfer`): train on ``[train_data]``, test on each building of
  ``[data]``; with ablation ``variants`` (sim2real), one row per variant;
- ``cold-conditions``, ``cold-paths`` (:mod:`.cold`): the DBMM paper's Figs. 3 and 4;
- ``rgbd-random``, ``rgbd-runs``, ``rgbd-lobo`` (:mod:`.rgbd`): the seed's Table VI analogue
  on RGB-D frames (its own fit and apply: a ``FrameClassifier`` on LBP features).

A further protocol is one module with a class registered by :func:`register_protocol`,
imported here.
"""

from placelab.evaluation.protocols.base import (
    FeatureCache,
    ScanProtocol,
    Split,
    SplitData,
    protocol_for,
    register_protocol,
)
from placelab.evaluation.protocols.cold import ColdConditions, ColdPaths
from placelab.evaluation.protocols.fitting import Fit, make_record
from placelab.evaluation.protocols.rgbd import RGBDLobo, RGBDRandom, RGBDRuns
from placelab.evaluation.protocols.runs import CrossProtocol, IntraProtocol
from placelab.evaluation.protocols.transfer import (
    MATCH_LASER,
    TransferProtocol,
    matched_train_specs,
    variant_train_data,
)

__all__ = [
    "MATCH_LASER",
    "ColdConditions",
    "ColdPaths",
    "CrossProtocol",
    "FeatureCache",
    "Fit",
    "IntraProtocol",
    "RGBDLobo",
    "RGBDRandom",
    "RGBDRuns",
    "ScanProtocol",
    "Split",
    "SplitData",
    "TransferProtocol",
    "make_record",
    "matched_train_specs",
    "protocol_for",
    "register_protocol",
    "variant_train_data",
]
