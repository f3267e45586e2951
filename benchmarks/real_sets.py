"""The labelled real logs that the real-data benchmarks score on, one entry per log.

Every benchmark that quotes a real-log figure iterates over :data:`REAL_SETS` (or a named
subset), so that each figure is reported per log. The logs and the labelled maps live in
``../shared/datasets-raw`` (read-only; set ``PLACELAB_SHARED`` to point elsewhere); label files
made by this project live beside this file in ``real-labels/`` and say in their README how each
was made. The Freiburg 079 building is an independent test: none of its logs or maps is ever
labelled here.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("PLACELAB_SHARED", REPO.parent / "shared"))
RAW = SHARED / "datasets-raw"
LABELS_DIR = Path(__file__).resolve().parent / "real-labels"
IPA = RAW / "ipa-freiburg-labeled-maps/training_maps/voronoi_random_field_training"


@dataclass(frozen=True)
class OwnMap:
    """``simulate --map`` arguments for the own-map path of a building."""

    map: Path
    labels: Path
    values: str
    resolution: float | None = None


@dataclass(frozen=True)
class RealSet:
    """One labelled real log.

    Attributes
    ----------
    name : str
        Short name used on the command line of the benchmarks (``--set NAME``).
    log : Path
        The real log in ``../shared``.
    labels : Path
        Per-scan labels, ``scan_index,timestamp,x,y,theta,label``.
    sensor : str
        The ``simulate --sensor`` preset whose beam layout matches the log.
    building : str
        The building the log was recorded in (two logs of one building share it).
    own_map : OwnMap or None
        The building's labelled occupancy map, for the own-map path, where one exists.
    how : str
        How the labels were made (one line).
    """

    name: str
    log: Path
    labels: Path
    sensor: str
    building: str
    own_map: OwnMap | None
    how: str

    def available(self) -> bool:
        """True when the log and its labels are both on disk."""
        return self.log.is_file() and self.labels.is_file()


REAL_SETS: dict[str, RealSet] = {
    "intel": RealSet(
        name="intel",
        log=RAW / "radish-carmen-corrected/intel-corrected.log.gz",
        labels=RAW / "intel-place-labels/intel-labels.csv",
        sensor="intel",
        building="intel",
        own_map=OwnMap(
            map=IPA / "original_maps/lab_intel_original.png",
            labels=IPA / "training_maps/training_intel.png",
            values="77=room,115=corridor,179=doorway",
            resolution=0.0438,
        ),
        how="shared: endpoints registered onto the ipa Intel label map with a smooth warp",
    ),
    "intel-lab": RealSet(
        name="intel-lab",
        log=RAW / "flirtlib-robotlaser1-logs/intel-lab.log",
        labels=LABELS_DIR / "intel-lab-labels.csv",
        sensor="intel",
        building="intel",
        own_map=OwnMap(
            map=IPA / "original_maps/lab_intel_original.png",
            labels=IPA / "training_maps/training_intel.png",
            values="77=room,115=corridor,179=doorway",
            resolution=0.0438,
        ),
        how="make_real_labels.py: endpoints registered (similarity) onto the ipa Intel map, "
        "poses looked up in training_intel.png (no warp)",
    ),
    "fr101": RealSet(
        name="fr101",
        log=RAW / "radish-carmen-corrected/freiburg-101-corrected.log.gz",
        labels=LABELS_DIR / "fr101-labels.csv",
        sensor="freiburg-front",
        building="fr101",
        own_map=OwnMap(
            map=IPA / "original_maps/Fr101_original.png",
            labels=IPA / "training_maps/training_Fr101.png",
            values="77=room,115=corridor,179=doorway",
            resolution=0.0477,
        ),
        how="make_real_labels.py: endpoints registered (similarity) onto the ipa Fr101 map, "
        "poses looked up in training_Fr101.png",
    ),
    "csail": RealSet(
        name="csail",
        log=RAW / "radish-carmen-corrected/csail-corrected.log.gz",
        labels=LABELS_DIR / "csail-labels.csv",
        sensor="sick-361",
        building="csail",
        own_map=OwnMap(
            map=LABELS_DIR / "maps/csail-map.yaml",
            labels=LABELS_DIR / "csail-polygons.yaml",
            values="corridor=corridor,room=room,doorway=doorway",
        ),
        how="make_real_labels.py: polygons drawn by hand over the log's own map "
        "(csail-polygons.yaml), poses looked up in them",
    ),
    "mit-cscail": RealSet(
        name="mit-cscail",
        log=RAW / "flirtlib-robotlaser1-logs/mit-cscail.log",
        labels=LABELS_DIR / "mit-cscail-labels.csv",
        sensor="sick-361",
        building="csail",
        own_map=OwnMap(
            map=LABELS_DIR / "maps/csail-map.yaml",
            labels=LABELS_DIR / "csail-polygons.yaml",
            values="corridor=corridor,room=room,doorway=doorway",
        ),
        how="make_real_labels.py: endpoints registered (similarity) onto the csail map, "
        "poses looked up in the polygons drawn over it (csail-polygons.yaml)",
    ),
    "aces": RealSet(
        name="aces",
        log=RAW / "radish-carmen-corrected/aces-corrected.log.gz",
        labels=LABELS_DIR / "aces-labels.csv",
        sensor="intel",
        building="aces",
        own_map=OwnMap(
            map=LABELS_DIR / "maps/aces-map.yaml",
            labels=LABELS_DIR / "aces-polygons.yaml",
            values="corridor=corridor",
        ),
        how="make_real_labels.py: corridor polygons drawn by hand over the log's own map "
        "(aces-polygons.yaml); the robot never leaves the corridors",
    ),
}


def available_sets(names: list[str] | None = None) -> list[RealSet]:
    """The sets named (all when ``names`` is None or empty) whose files are on disk."""
    chosen = [REAL_SETS[n] for n in names] if names else list(REAL_SETS.values())
    return [s for s in chosen if s.available()]


def ready_scans(s: RealSet):  # type: ignore[no-untyped-def]
    """``(ready model name, classifier, labelled scans)`` of set ``s``: the ready model
    ``placelab classify LOG`` picks for the log's layout, and the log with its labels,
    resampled to that model's layout where they differ (as ``classify`` does)."""
    from placelab.classifier import choose_ready_model, load_ready_model
    from placelab.io import read_labels_for, read_scans

    scans = read_labels_for(read_scans(s.log), s.labels)
    ready, _why = choose_ready_model(scans.layout)
    clf = load_ready_model(ready)
    if not clf.layout.matches(scans.layout):
        scans = scans.resample(clf.layout)
    return ready.name, clf, scans
