"""placelab: semantic place classification from 2D laser scans (and RGB-D features).

Layers (imports point downwards only)::

    scan        the columnar scan data model (no placelab imports)
    io          readers and writers of files -> ScanSet
    sim         simulator: floor plans, trajectories, ray casting -> ScanSet
    features    the 50 B & P geometric features of a scan
    models      base classifiers, DBMM, baselines, persistence
    evaluation  metrics, protocols, reports, plots
    cli         the ``placelab`` command
"""

from placelab.exceptions import PlacelabError

__version__ = "0.1.0"

__all__ = ["PlacelabError", "__version__"]
