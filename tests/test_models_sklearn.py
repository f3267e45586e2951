"""scikit-learn's estimator checks on placelab's models."""

from __future__ import annotations

from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.utils.estimator_checks import parametrize_with_checks

from placelab.models import (
    CalibratedSVC,
    DBMMClassifier,
    HMMClassifier,
    LearnedDBMMClassifier,
    ScanEncoderClassifier,
    SubsetClassifier,
)


def _bases():
    # Column [0] exists for every matrix the checks build (some have a single feature); naive
    # Bayes keeps the ~1000 fits of the checks fast.
    return [("nb_all", GaussianNB(), None), ("nb_0", GaussianNB(), [0])]


ESTIMATORS = [
    CalibratedSVC(random_state=0),
    ScanEncoderClassifier(max_iter=50, min_steps=0, random_state=0),
    SubsetClassifier(LogisticRegression(), None),
    DBMMClassifier(_bases(), time_slice=0, cv=3, random_state=0),
    DBMMClassifier(_bases(), time_slice=1, cv=3, random_state=0),
    HMMClassifier(_bases(), cv=3, random_state=0),
    LearnedDBMMClassifier(_bases(), decision="argmax", cv=3, random_state=0),
    LearnedDBMMClassifier(_bases(), transitions="none", cv=3, random_state=0),
]


def expected_failed_checks(estimator) -> dict[str, str]:
    """Checks that contradict a temporal model by design (documented in docs/models.md)."""
    # The check gives some rows weight 0, which placelab refuses (leave the row out); and
    # weighted rows are not repeated rows here: the calibration and out-of-fold splits and the
    # filter run over rows, so a row repeated w times lands in several folds and filter
    # steps, a row of weight w in one (docs/few-labels.md).
    weights = {
        "check_sample_weight_equivalence_on_dense_data": "zero weights are refused, and the "
        "calibration / out-of-fold splits and the filter run over rows"
    }
    return {**_failed_checks(estimator), **weights}


def _failed_checks(estimator) -> dict[str, str]:
    temporal = (
        isinstance(estimator, HMMClassifier)
        or (isinstance(estimator, DBMMClassifier) and estimator.time_slice > 0)
        or (isinstance(estimator, LearnedDBMMClassifier) and estimator.transitions != "none")
    )
    if isinstance(estimator, LearnedDBMMClassifier) and estimator.decision == "fbar":
        # By specification (docs/models.md): predict_proba is the calibrated posterior and
        # predict adds per-class F-bar offsets, so the two disagree on purpose near ties.
        return {
            "check_classifiers_train": "predict adds the F-bar decision offsets to the "
            "posterior; predict_proba stays calibrated, so their arg-max differ near ties"
        }
    if not temporal:
        return {}
    why = (
        "the posterior of a row depends on the earlier rows of its run (runs=None: one run in "
        "row order), so predictions change when rows are reordered or taken apart"
    )
    failed = {
        "check_methods_subset_invariance": why,
        "check_methods_sample_order_invariance": why,
    }
    if isinstance(estimator, DBMMClassifier):
        # Eq. 3 multiplies in the previous posterior whatever the data; on the checks' shuffled
        # i.i.d. blobs that mixes unrelated samples (static mixture 0.94, T=1 0.76 < 0.83). The
        # HMM learns near-uniform transitions from shuffled labels and passes.
        failed["check_classifiers_train"] = (
            "eq. 3 assumes consecutive rows of a run are related; the check's rows are shuffled"
        )
    return failed


@parametrize_with_checks(
    ESTIMATORS, expected_failed_checks=expected_failed_checks, xfail_strict=True
)
def test_sklearn_compatible(estimator, check) -> None:
    check(estimator)
