"""Named model configurations: the seed's DBMMs and the baselines of the reports."""

from __future__ import annotations

from typing import Any

from sklearn.base import BaseEstimator

from placelab.models.base import CalibratedSVC, SubsetClassifier, make_mlp
from placelab.models.dbmm import DBMMClassifier, HMMClassifier
from placelab.models.encoder import ScanEncoderClassifier
from placelab.models.errors import ModelError
from placelab.models.learned import LearnedDBMMClassifier
from placelab.models.trees import BoostedTreesClassifier

#: What each preset is (shown by ``placelab`` commands and docs/models.md).
MODEL_DESCRIPTIONS: dict[str, str] = {
    "dbmm": "laser DBMM: calibrated RBF-SVM on B + calibrated RBF-SVM on P, entropy weights, T=1",
    "dbmm-rgbd": "RGB-D DBMM: calibrated RBF-SVM + MLP on the same (all) features",
    "svm-b": "single calibrated RBF-SVM on the 39 B features (no temporal model)",
    "svm-p": "single calibrated RBF-SVM on the 11 P features (no temporal model)",
    "svm-bp": "single calibrated RBF-SVM on all 50 features (no temporal model)",
    "voting": "soft voting: SVM-B and SVM-P averaged with fixed weights 0.5/0.5 (T=0)",
    "hmm": "HMM forward filter (learned transitions) on the entropy-weighted SVM-B/SVM-P mixture",
    "dbmm-learned": (
        "learned DBMM (recommended): SVM-B + SVM-P + SVM-B+P + gradient-boosted trees on the 50 "
        "features and the clearance cues, out-of-fold log-loss weights, tempered forward "
        "filter with transitions per metre, F-bar decision offsets"
    ),
    "dbmm-learned-enc": (
        "dbmm-learned plus a learned scan encoder (an MLP over the polar range profile) as a "
        "fifth member"
    ),
    "dbmm-learned-rgbd": (
        "learned RGB-D DBMM (recommended for frames): calibrated RBF-SVM + MLP as dbmm-rgbd, "
        "out-of-fold log-loss weights, tempered forward filter, F-bar decision offsets"
    ),
}
MODEL_NAMES: tuple[str, ...] = tuple(MODEL_DESCRIPTIONS)
#: Presets with a member on the clearance cues and the horizon block (``FeatureConfig(cues=True,
#: horizon=True)``: the feature matrix has the 50 features, then the cues, then the 50 at the
#: fixed 5 m horizon; the other members still read their subsets).
CUE_PRESETS: frozenset[str] = frozenset({"dbmm-learned", "dbmm-learned-enc"})
#: Presets with a member on the range profile (``FeatureConfig(cues=True, profile=True)``:
#: the profile's columns follow the cues).
PROFILE_PRESETS: frozenset[str] = frozenset({"dbmm-learned-enc"})


def _laser_bases(random_state: int | None) -> list[tuple[str, BaseEstimator, str]]:
    return [
        ("svm_b", CalibratedSVC(random_state=random_state), "B"),
        ("svm_p", CalibratedSVC(random_state=random_state), "P"),
    ]


def _rgbd_bases(random_state: int | None) -> list[tuple[str, BaseEstimator, None]]:
    return [
        ("svm", CalibratedSVC(random_state=random_state), None),
        ("mlp", make_mlp(random_state=random_state), None),
    ]


def make_model(
    name: str, *, random_state: int | None = None, trail: bool = False, **params: Any
) -> BaseEstimator:
    """A fresh (unfitted) model of preset ``name``.

    Parameters
    ----------
    name : str
        One of :data:`MODEL_NAMES` (described in :data:`MODEL_DESCRIPTIONS`).
    random_state : int or None, default=None
        Seeds the base classifiers' calibration folds, the MLP and DBMM's out-of-fold split.
    trail : bool, default=False
        The trees of :data:`CUE_PRESETS` also read the trail block (subset ``"HCT"``, the
        matrix of ``FeatureConfig(trail=True)``); an error for the other presets, which have
        no member to read it.
    **params : Any
        Then applied with ``set_params``, so both the model's own parameters
        (``time_slice=2``) and nested ones (``svm_b__C=10``, ``estimator__gamma=0.1`` for the
        ``svm-*`` presets) work.

    Returns
    -------
    BaseEstimator
        The unfitted model.

    Raises
    ------
    ModelError
        For an unknown name or a parameter the model does not have.
    """
    if trail and name not in CUE_PRESETS:
        raise ModelError(
            f"model {name!r} has no member that reads the trail block; expected one of "
            f"{sorted(CUE_PRESETS)}"
        )
    if name == "dbmm":
        model: BaseEstimator = DBMMClassifier(_laser_bases(random_state), random_state=random_state)
    elif name == "dbmm-rgbd":
        model = DBMMClassifier(_rgbd_bases(random_state), random_state=random_state)
    elif name == "dbmm-learned-rgbd":
        # the same members as dbmm-rgbd, so the two differ only in how they are combined
        model = LearnedDBMMClassifier(_rgbd_bases(random_state), random_state=random_state)
    elif name in ("svm-b", "svm-p", "svm-bp"):
        subset = name.split("-")[1].upper()
        model = SubsetClassifier(CalibratedSVC(random_state=random_state), subset)
    elif name == "voting":
        model = DBMMClassifier(
            _laser_bases(random_state),
            weighting="fixed",
            weights=[0.5, 0.5],
            time_slice=0,
            random_state=random_state,
        )
    elif name in ("dbmm-learned", "dbmm-learned-enc"):
        # A third SVM on all 50 features: +0.4 out-of-fold F-bar points on average over 8
        # training sets (better on 5, equal on 2), at 1.6x DBMM's fit CPU (docs/models.md).
        # solver="auto": above DEFAULT_MAX_SAMPLES rows each SVM trains on evenly thinned
        # rows with C scaled by the thinning factor (70k scans in < 60 s, within 1 F-bar
        # point of the exact path on the same rows; docs/models.md, Fast training)
        # Gradient-boosted trees on the 50 + the clearance cues: the member that sees the
        # passage width through the robot (doorways; docs/models.md, "Clearance cues"). It
        # reads the 50 at the fixed 5 m horizon ("HC"), not at the model's range cap: the
        # member with most of the weight then does not swing with the range choice
        # (docs/features.md, "Range handling"); at the default 5 m cap it is "BPC".
        members: list[tuple[str, BaseEstimator, str]] = [
            *(
                (member, CalibratedSVC(random_state=random_state, solver="auto"), subset)
                for member, subset in (("svm_b", "B"), ("svm_p", "P"), ("svm_bp", "BP"))
            ),
            # with the trail, also the 50 of the last metres' full circle ("HCT")
            ("gbt", BoostedTreesClassifier(random_state=random_state), "HCT" if trail else "HC"),
        ]
        if name == "dbmm-learned-enc":
            # the scan encoder on the range profile (docs/models.md, "Scan encoder"); not in
            # dbmm-learned because it did not help on the labelled real logs there
            from placelab.features import PROFILE_BINS

            members.append(
                ("enc", ScanEncoderClassifier(sectors=PROFILE_BINS, random_state=random_state),
                 "R")
            )  # fmt: skip
        model = LearnedDBMMClassifier(members, random_state=random_state)
    elif name == "hmm":
        model = HMMClassifier(_laser_bases(random_state), random_state=random_state)
    else:
        raise ModelError(f"unknown model {name!r}; expected one of {', '.join(MODEL_NAMES)}")
    if params:
        try:
            model.set_params(**params)
        except ValueError as exc:
            raise ModelError(f"model {name!r}: {exc}") from exc
    return model
