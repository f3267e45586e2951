"""The numerical core of DBMM: entropy weights (spec eq. 4/5) and the dynamic posterior (eq. 3).

Everything here works on plain probability arrays, so the formulas can be tested against hand
computations without any classifier. The time recursion runs in numba; one step of it
(:func:`_dbmm_step`) is shared by the batch filter and the online filter, so both produce the
same floating-point numbers.
"""

from __future__ import annotations

import warnings
from collections import deque

import numpy as np
from numba import njit
from scipy.linalg import expm, logm

from placelab.models.errors import ModelError

#: Floor applied to probabilities before a logarithm (spec: clip to [1e-12, 1]).
PROB_FLOOR = 1e-12


def mean_entropy(proba: np.ndarray) -> float:
    """Mean Shannon entropy (nats) of the rows of ``proba`` (M, K): spec eq. 4.

    ``H = mean_t -sum_c p log(clip(p, 1e-12, 1))``.

    Parameters
    ----------
    proba : ndarray
        ``(M, K)`` class probabilities, M >= 1.

    Returns
    -------
    float
        The mean entropy (nats).
    """
    p = np.asarray(proba, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] == 0:
        raise ModelError(f"mean_entropy expects a non-empty (M, K) array, got shape {p.shape}")
    logp = np.log(np.clip(p, PROB_FLOOR, 1.0))
    return float(np.mean(-np.sum(p * logp, axis=1)))


def entropy_weights(entropies: np.ndarray) -> np.ndarray:
    """Weights of spec eq. 5 from the mean entropies ``H_i`` (n,) of n base classifiers.

    ``w_i = (1 - H_i / sum_j H_j) / sum_k (1 - H_k / sum_j H_j)``; one classifier gets weight 1,
    and all-zero entropies give uniform weights.

    Parameters
    ----------
    entropies : ndarray
        ``(n,)`` mean entropies ``H_i`` (nats, finite, >= 0), n >= 1.

    Returns
    -------
    ndarray
        ``(n,)`` weights summing to 1.
    """
    h = np.asarray(entropies, dtype=np.float64)
    if h.ndim != 1 or h.size == 0:
        raise ModelError(f"entropy_weights expects a non-empty 1-d array, got shape {h.shape}")
    if not np.all(np.isfinite(h)) or np.any(h < 0):
        raise ModelError(f"entropies must be finite and >= 0, got {h.tolist()}")
    n = h.size
    total = h.sum()
    if n == 1 or total == 0.0:
        return np.full(n, 1.0 / n)
    raw = 1.0 - h / total
    return raw / raw.sum()


def check_weights(weights: object, n: int) -> np.ndarray:
    """Validate user weights for ``weighting="fixed"`` and normalise them to sum to 1.

    Parameters
    ----------
    weights : object
        The weights given (n finite numbers >= 0, not all 0).
    n : int
        Number of base classifiers.

    Returns
    -------
    ndarray
        ``(n,)`` weights summing to 1.

    Raises
    ------
    ModelError
        For None, a wrong count or bad values.
    """
    if weights is None:
        raise ModelError('weighting="fixed" needs weights=[w_1, ..., w_n], got None')
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (n,):
        raise ModelError(
            f"weights must have one entry per base classifier ({n}), got shape {w.shape}"
        )
    if not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise ModelError(f"weights must be finite, >= 0 and not all 0, got {w.tolist()}")
    return w / w.sum()


def mix(probas: list[np.ndarray], weights: np.ndarray) -> np.ndarray:
    """Static mixture of spec eq. 1: ``m = sum_i w_i p_i`` (M, K), summed in classifier order.

    Parameters
    ----------
    probas : list of ndarray
        n arrays ``(M, K)``, one per base classifier.
    weights : ndarray
        ``(n,)`` weights.

    Returns
    -------
    ndarray
        ``(M, K)`` mixture.
    """
    out = weights[0] * probas[0]
    for w, p in zip(weights[1:], probas[1:], strict=True):
        out = out + w * p
    return out


@njit(cache=True)
def _exp_normalise(out, best):  # pragma: no cover
    """In place: log values -> probabilities summing to 1 (shifted by the maximum ``best``)."""
    total = 0.0
    for c in range(out.shape[0]):
        e = np.exp(out[c] - best)
        out[c] = e
        total += e
    for c in range(out.shape[0]):
        out[c] /= total


@njit(cache=True)
def _dbmm_step(mix_t, log_prior, hist, n_hist, time_slice, alpha, pos, out):  # pragma: no cover
    """One step of eq. 3 in log space; writes post_t to ``out`` and pushes log s(post_t).

    ``hist`` (max(T,1), K) is a ring buffer of log s(post_{t-k}); its first ``n_hist`` rows are
    valid (fewer than T at the start of a run: the missing posteriors are uniform, i.e. a
    constant that the normalisation removes). Returns the next ring position.
    """
    k_cls = mix_t.shape[0]
    best = -np.inf
    for c in range(k_cls):
        v = log_prior[c] + np.log(max(mix_t[c], 1e-12))
        for k in range(n_hist):
            v += hist[k, c]
        out[c] = v
        if v > best:
            best = v
    _exp_normalise(out, best)
    if time_slice > 0:
        for c in range(k_cls):
            hist[pos, c] = np.log(max((1.0 - alpha) * out[c] + alpha / k_cls, 1e-12))
        pos = (pos + 1) % time_slice
    return pos


@njit(cache=True)
def _dbmm_batch(mixture, log_prior, starts, time_slice, alpha):  # pragma: no cover
    m, k_cls = mixture.shape
    out = np.empty((m, k_cls))
    hist = np.zeros((max(time_slice, 1), k_cls))
    n_hist = 0
    pos = 0
    for t in range(m):
        if starts[t]:
            n_hist = 0
            pos = 0
        pos = _dbmm_step(mixture[t], log_prior, hist, n_hist, time_slice, alpha, pos, out[t])
        if n_hist < time_slice:
            n_hist += 1
    return out


@njit(cache=True)
def _hmm_step(emit_t, log_init, transmat, prev, first, out):  # pragma: no cover
    """One forward step: out ∝ emit_t * (trans^T prev) (or * init at a run start), log space."""
    k_cls = emit_t.shape[0]
    best = -np.inf
    for c in range(k_cls):
        if first:
            v = log_init[c]
        else:
            # log sum_j prev_j A_jc, with prev already normalised (no underflow for K classes)
            acc = 0.0
            for j in range(k_cls):
                acc += prev[j] * transmat[j, c]
            v = np.log(max(acc, 1e-300))
        v += np.log(max(emit_t[c], 1e-12))
        out[c] = v
        if v > best:
            best = v
    _exp_normalise(out, best)


@njit(cache=True)
def _hmm_batch(emission, log_init, transmats, starts):  # pragma: no cover
    """Forward filter over rows grouped by run; ``transmats[t]`` (K, K) is the matrix into
    row t (a broadcast view when every row has the same)."""
    m, k_cls = emission.shape
    out = np.empty((m, k_cls))
    for t in range(m):
        first = starts[t] or t == 0
        prev = out[t - 1] if t > 0 else out[0]
        _hmm_step(emission[t], log_init, transmats[t], prev, first, out[t])
    return out


def transition_generator(transmat: np.ndarray, step_length: float) -> np.ndarray | None:
    """Generator ``G`` (K, K) per metre of a per-scan transition matrix ``A`` (K, K) counted at
    a mean of ``step_length`` metres between scans: ``expm(G * d)`` is the transition over
    ``d`` metres, ``expm(G * step_length) = A``. None when ``A`` has no real logarithm (or
    ``step_length`` is not > 0): the caller then keeps the per-scan matrix.

    Transitions are a property of the building and of the distance driven, not of how often
    the laser is logged: a model counted on scans 0.15 m apart applied per scan to a log with
    one scan per 0.67 m (the Intel log) is far too sticky.

    Parameters
    ----------
    transmat : ndarray
        ``(K, K)`` per-scan transition matrix ``A``.
    step_length : float
        Mean metres between the scans it was counted on.

    Returns
    -------
    ndarray or None
        ``(K, K)`` generator per metre, or None.
    """
    if not (np.isfinite(step_length) and step_length > 0):
        return None
    a = np.asarray(transmat, dtype=np.float64)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        # scipy warns when A is nearly singular (a class almost never left, or entered,
        # between two scans): its logarithm is then not accurate, so keep per-scan
        warnings.simplefilter("error")
        try:
            g = np.asarray(logm(a))
        except (ValueError, np.linalg.LinAlgError, Warning):
            return None
    if not np.all(np.isfinite(g)) or np.abs(np.imag(g)).max() > 1e-9:
        return None
    return np.real(g) / float(step_length)


class GeneratorExp:
    """Transition matrices ``expm(G * d)`` (clipped at 0, rows renormalised) of one generator
    G (K, K) per metre, for any number of distances d.

    By G's eigendecomposition, ``V diag(exp(lambda d)) V^-1``: one small product per matrix
    where scipy's ``expm`` runs a Pade approximation with scaling and squaring per call, which
    dominated the online step. The decomposition is kept only where it reproduces ``expm``
    to 1e-12 at distances from 1 cm to 20 m; otherwise (defective or ill-conditioned
    eigenvectors) every call goes to ``expm``. Built once per batch call and once per online
    filter; never stored in a model file.

    Parameters
    ----------
    generator : ndarray
        G (K, K) per metre.
    """

    #: Distances (m) at which the decomposition is checked against ``expm``.
    PROBES: tuple[float, ...] = (0.01, 0.3, 1.0, 4.0, 20.0)
    #: Largest entry difference allowed against ``expm`` at the probes.
    TOLERANCE: float = 1e-12

    def __init__(self, generator: np.ndarray) -> None:
        self.generator = np.ascontiguousarray(generator, dtype=np.float64)
        self._eig: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        try:
            lam, vec = np.linalg.eig(self.generator)
            inv = np.linalg.inv(vec)
        except np.linalg.LinAlgError:
            return
        if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(inv))):
            return
        self._eig = (lam, vec, inv)
        probes = np.asarray(self.PROBES)
        exact = expm(self.generator[None, :, :] * probes[:, None, None])
        if not np.abs(self._raw(probes) - exact).max() <= self.TOLERANCE:
            self._eig = None

    @property
    def exact(self) -> bool:
        """True when every call goes to scipy's ``expm`` (no usable eigendecomposition)."""
        return self._eig is None

    def _raw(self, d: np.ndarray) -> np.ndarray:
        if self._eig is None:
            return np.asarray(expm(self.generator[None, :, :] * d[:, None, None]))
        lam, vec, inv = self._eig
        e = np.exp(lam[None, :] * d[:, None])  # (M, K), complex where G has complex pairs
        return np.einsum("ij,mj,jk->mik", vec, e, inv).real

    def __call__(self, steps: np.ndarray) -> np.ndarray:
        """Matrices (M, K, K) for finite distances ``steps`` (M,) >= 0 in metres."""
        mats = np.maximum(self._raw(np.asarray(steps, dtype=np.float64)), 0.0)
        return mats / mats.sum(axis=2, keepdims=True)


def step_transmats(
    generator: np.ndarray | GeneratorExp, steps: np.ndarray, fallback: np.ndarray
) -> np.ndarray:
    """Transition matrices (M, K, K), ``expm(G * steps[t])`` for the metres driven into each
    row (:class:`GeneratorExp`). Entries are clipped at 0 and rows renormalised (the
    logarithm of a counted matrix need not be an exact generator).

    Parameters
    ----------
    generator : ndarray or GeneratorExp
        G (K, K) or a :class:`GeneratorExp` of it built earlier.
    steps : ndarray
        ``(M,)`` metres driven into each row (NaN: unknown).
    fallback : ndarray
        ``(K, K)`` the matrix of rows whose step is NaN (the per-scan matrix).

    Returns
    -------
    ndarray
        ``(M, K, K)`` C-contiguous.
    """
    d = np.asarray(steps, dtype=np.float64)
    gexp = generator if isinstance(generator, GeneratorExp) else GeneratorExp(generator)
    known = np.isfinite(d)
    out = np.empty((d.shape[0], *gexp.generator.shape))
    out[~known] = fallback
    if known.any():
        out[known] = gexp(np.maximum(d[known], 0.0))
    return np.ascontiguousarray(out)


def step_tempering(tau: float, steps: object, unit: float | None, n_rows: int) -> np.ndarray:
    """Tempering exponents (M,) that follow the metres driven: ``1 - (1 - tau) ** (d_t / unit)``
    for the metres ``d_t = max(steps[t], unit)`` into each row (``steps`` (M,); NaN or None:
    ``unit``), so a row ``unit`` metres or less after the previous one gets ``tau``.

    The exponent discounts the evidence a scan shares with the scans just before it (seen
    from almost the same place, it repeats most of what they showed). If the shared part
    decays with the distance between the poses as ``exp(-d / l)``, a scan brings the fraction
    ``1 - exp(-d / l)`` of new evidence; ``tau`` fitted at the training runs' mean step
    ``unit`` fixes ``l = -unit / log(1 - tau)``. A log with one scan per 0.67 m, filtered with
    the ``tau`` of scans 0.14 m apart, would discount scans that share almost nothing, and a
    class seen in one scan (a doorway passed at that spacing) could not win against the
    transition prior. Steps shorter than ``unit`` keep ``tau`` (no extrapolation below the
    training spacing: a robot turning on the spot moves a few millimetres and still sees a
    new view, which the distance does not measure). ``tau = 1`` (no tempering) stays 1.

    Parameters
    ----------
    tau : float
        The exponent at ``unit`` metres per scan.
    steps : array_like or None
        ``(M,)`` metres driven into each row (>= 0; NaN or None: ``unit``).
    unit : float or None
        The training runs' mean step (m); None (a model fitted without steps): ``tau`` for
        every row.
    n_rows : int
        M.

    Returns
    -------
    ndarray
        ``(M,)`` exponents.
    """
    t = float(tau)
    if unit is None or not (np.isfinite(unit) and unit > 0) or t >= 1.0 or steps is None:
        return np.full(n_rows, t)
    d = np.asarray(steps, dtype=np.float64)
    if d.shape != (n_rows,):
        raise ModelError(f"steps must have shape ({n_rows},) like the rows, got {d.shape}")
    if np.any(d < 0):
        raise ModelError("steps must be >= 0 metres (or NaN for unknown)")
    d = np.where(np.isfinite(d), np.maximum(d, float(unit)), float(unit))
    return 1.0 - (1.0 - t) ** (d / float(unit))


def run_codes(runs: object, n_rows: int) -> np.ndarray:
    """Integer run codes (M,) from explicit run ids (any hashable dtype); None means one run.

    Parameters
    ----------
    runs : array_like or None
        ``(M,)`` run ids, or None (one run).
    n_rows : int
        M.

    Returns
    -------
    ndarray
        ``(M,)`` int64 codes ``0..n_runs - 1``.
    """
    if runs is None:
        return np.zeros(n_rows, dtype=np.int64)
    r = np.asarray(runs)
    if r.ndim != 1 or r.shape[0] != n_rows:
        raise ModelError(f"runs must have shape ({n_rows},) like the rows of X, got {r.shape}")
    _, codes = np.unique(r, return_inverse=True)
    return codes.astype(np.int64).ravel()


def by_run(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row order that groups runs (stable, so each run keeps its row order) and the run-start
    flags (M,) in that order. Runs may be interleaved in the input; they are never inferred from
    row order.

    Parameters
    ----------
    codes : ndarray
        ``(M,)`` run codes.

    Returns
    -------
    order : ndarray
        ``(M,)`` row order.
    starts : ndarray
        ``(M,)`` bool, the first row of each run in that order.
    """
    order = np.argsort(codes, kind="stable")
    sorted_codes = codes[order]
    starts = np.ones(codes.shape[0], dtype=np.bool_)
    starts[1:] = sorted_codes[1:] != sorted_codes[:-1]
    return order, starts


def _check_mixture(mixture: np.ndarray) -> np.ndarray:
    m = np.ascontiguousarray(mixture, dtype=np.float64)
    if m.ndim != 2 or m.shape[1] == 0:
        raise ModelError(f"expected class probabilities of shape (M, K), got {m.shape}")
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise ModelError("class probabilities must be finite and >= 0")
    return m


def dynamic_posterior(
    mixture: np.ndarray,
    runs: object = None,
    *,
    time_slice: int = 1,
    alpha: float = 0.1,
    prior: np.ndarray | None = None,
) -> np.ndarray:
    """Dynamic posterior of spec eq. 3 for every row of ``mixture`` (M, K).

    ``post_t ∝ prior * m_t * prod_{k=1..T} s(post_{t-k})`` with ``s(p) = (1-alpha) p + alpha/K``,
    restarted (missing previous posteriors uniform) at the first row of every run. Computed in
    log space.

    Parameters
    ----------
    mixture : ndarray
        ``(M, K)`` static mixtures ``m_t`` (finite, >= 0).
    runs : array_like or None, default=None
        ``(M,)`` each row's run (any hashable ids; None: one run); rows of one run are taken
        in their order in the array.
    time_slice : int, default=1
        T, the number of previous posteriors (>= 0).
    alpha : float, default=0.1
        The smoothing of ``s(p)``, in [0, 1).
    prior : ndarray or None, default=None
        ``(K,)`` class prior; defaults to uniform.

    Returns
    -------
    ndarray
        ``(M, K)`` rows that sum to 1.
    """
    m = _check_mixture(mixture)
    k_cls = m.shape[1]
    t_slice, a = check_filter_params(time_slice, alpha)
    log_prior = _log_prior(prior, k_cls)
    codes = run_codes(runs, m.shape[0])
    order, starts = by_run(codes)
    post = _dbmm_batch(np.ascontiguousarray(m[order]), log_prior, starts, t_slice, a)
    out = np.empty_like(post)
    out[order] = post
    return out


def hmm_forward(
    emission: np.ndarray,
    transmat: np.ndarray,
    init: np.ndarray,
    runs: object = None,
) -> np.ndarray:
    """Causal HMM forward filter: ``post_t ∝ e_t * (A^T post_{t-1})``, ``post_0 ∝ e_0 * init``,
    restarted at every run.

    Parameters
    ----------
    emission : ndarray
        ``(M, K)`` (scaled) likelihoods.
    transmat : ndarray
        ``(K, K)`` with rows ``A[j, c] = P(c_t = c | c_{t-1} = j)``, or ``(M, K, K)``: row t's
        own matrix, into row t, as :func:`step_transmats` gives.
    init : ndarray
        ``(K,)`` the initial distribution.
    runs : array_like or None, default=None
        ``(M,)`` each row's run (None: one run); rows of a run in array order.

    Returns
    -------
    ndarray
        ``(M, K)`` filtered posteriors.
    """
    e = _check_mixture(emission)
    k_cls = e.shape[1]
    trans = check_transmat(transmat, e.shape[0], k_cls)
    log_init = _log_prior(init, k_cls)
    codes = run_codes(runs, e.shape[0])
    order, starts = by_run(codes)
    post = _hmm_batch(np.ascontiguousarray(e[order]), log_init, per_row(trans, order), starts)
    out = np.empty_like(post)
    out[order] = post
    return out


def per_row(trans: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Transition matrices (M, K, K) in row ``order``.

    Parameters
    ----------
    trans : ndarray
        ``(M, K, K)``, reordered, or ``(K, K)``, returned as a broadcast view (no copy).
    order : ndarray
        ``(M,)`` row order.

    Returns
    -------
    ndarray
        ``(M, K, K)``.
    """
    if trans.ndim == 3:
        return np.ascontiguousarray(trans[order])
    return np.broadcast_to(trans, (order.shape[0], *trans.shape))


def mean_step(steps: np.ndarray, codes: np.ndarray) -> float:
    """Mean metres (float) between consecutive rows of the same run (``codes``, rows of a run
    in array order), over the rows whose step is known; NaN if there is none. The unit of a
    per-scan transition matrix counted over these rows.

    Parameters
    ----------
    steps : ndarray
        ``(M,)`` metres driven into each row (>= 0, NaN unknown).
    codes : ndarray
        ``(M,)`` run codes.

    Returns
    -------
    float
        Mean step (m), or NaN.
    """
    d = np.asarray(steps, dtype=np.float64)
    if d.shape != codes.shape:
        raise ModelError(f"steps must have shape {codes.shape} like the rows of X, got {d.shape}")
    order = np.argsort(codes, kind="stable")
    same = codes[order][1:] == codes[order][:-1]
    inner = d[order][1:][same]
    inner = inner[np.isfinite(inner)]
    if np.any(inner < 0):
        raise ModelError("steps must be >= 0 metres (or NaN for unknown)")
    return float(inner.mean()) if inner.size else float("nan")


def check_transmat(transmat: np.ndarray, n_rows: int, k_cls: int) -> np.ndarray:
    """A transition matrix (K, K) or one per row (M, K, K), contiguous float64, >= 0.

    Parameters
    ----------
    transmat : ndarray
        The matrix or matrices given.
    n_rows : int
        M.
    k_cls : int
        K.

    Returns
    -------
    ndarray
        The checked matrix or matrices.
    """
    trans = np.ascontiguousarray(transmat, dtype=np.float64)
    if trans.shape not in ((k_cls, k_cls), (n_rows, k_cls, k_cls)):
        raise ModelError(
            f"transmat must be ({k_cls}, {k_cls}) or ({n_rows}, {k_cls}, {k_cls}), got "
            f"{trans.shape}"
        )
    if not np.all(np.isfinite(trans)) or np.any(trans < 0):
        raise ModelError("transmat must be finite and >= 0")
    return trans


def count_transitions(
    y_idx: np.ndarray, codes: np.ndarray, k: int, smoothing: float
) -> np.ndarray:
    """Row-stochastic transitions (K, K), ``A[j, c] = P(c_t = c | c_{t-1} = j)``, counted over
    consecutive rows of the same run (``codes``, rows of a run in array order) plus
    ``smoothing`` pseudo-counts per cell (a symmetric Dirichlet prior on each row).

    Parameters
    ----------
    y_idx : ndarray
        ``(M,)`` class indices.
    codes : ndarray
        ``(M,)`` run codes.
    k : int
        K.
    smoothing : float
        Pseudo-count per cell (>= 0).

    Returns
    -------
    ndarray
        ``(K, K)`` row-stochastic matrix.
    """
    order = np.argsort(codes, kind="stable")
    same = codes[order][1:] == codes[order][:-1]
    prev, nxt = y_idx[order][:-1][same], y_idx[order][1:][same]
    counts = np.full((k, k), float(smoothing))
    np.add.at(counts, (prev, nxt), 1.0)
    totals = counts.sum(axis=1, keepdims=True)
    # a class never followed by anything (and no smoothing): any next class
    return np.where(totals > 0, counts / np.where(totals > 0, totals, 1.0), 1.0 / k)


def check_filter_params(time_slice: object, alpha: object) -> tuple[int, float]:
    """Validate T (int >= 0) and alpha (in [0, 1)).

    Parameters
    ----------
    time_slice : object
        T given.
    alpha : object
        alpha given.

    Returns
    -------
    tuple of (int, float)
        ``(T, alpha)``.
    """
    if isinstance(time_slice, bool) or not isinstance(time_slice, int | np.integer):
        raise ModelError(f"time_slice must be an integer >= 0, got {time_slice!r}")
    if time_slice < 0:
        raise ModelError(f"time_slice must be >= 0, got {time_slice}")
    a = float(alpha)  # type: ignore[arg-type]
    if not 0.0 <= a < 1.0:
        raise ModelError(f"alpha must be in [0, 1), got {alpha!r}")
    return int(time_slice), a


def _log_prior(prior: np.ndarray | None, k_cls: int) -> np.ndarray:
    if prior is None:
        return np.zeros(k_cls)
    p = np.asarray(prior, dtype=np.float64)
    if p.shape != (k_cls,) or not np.all(np.isfinite(p)) or np.any(p < 0) or p.sum() <= 0:
        raise ModelError(f"prior must be {k_cls} finite non-negative numbers, got {p.tolist()}")
    return np.log(np.maximum(p / p.sum(), PROB_FLOOR))


# ---- fixed-lag smoothing ------------------------------------------------------------------------
# Each pending scan t keeps the joint J_t[i, j] = P(c_t = i, c_now = j | scans up to now) of its
# class and the newest scan's class (K x K, normalised). A new scan u with transition matrix
# A_u (into u) and emission e_u moves every pending joint one step, J_t <- J_t A_u diag(e_u)
# (normalised), and adds its own J_u = diag(filter posterior of u). Scan t is final once the
# robot has driven ``lag`` metres past it: its lagged posterior is the row sum of J_t,
# P(c_t | scans up to the first one >= lag metres later). Batch and online call the same
# kernels, so both give the same floating-point numbers; lag 0 returns the filter itself (the
# row sums of a diagonal) and a lag longer than the run the forward-backward smoother.


@njit(cache=True)
def _lag_advance(buf, head, n, trans, emit):  # pragma: no cover
    """Move the ``n`` pending joints of the ring ``buf`` (C, K, K) from ``head`` one scan on."""
    cap, k_cls = buf.shape[0], buf.shape[1]
    tmp = np.empty(k_cls)
    for i in range(n):
        s = (head + i) % cap
        total = 0.0
        for a in range(k_cls):
            for b in range(k_cls):
                acc = 0.0
                for c in range(k_cls):
                    acc += buf[s, a, c] * trans[c, b]
                tmp[b] = acc * max(emit[b], 1e-12)
            for b in range(k_cls):
                buf[s, a, b] = tmp[b]
                total += tmp[b]
        for a in range(k_cls):
            for b in range(k_cls):
                buf[s, a, b] /= total


@njit(cache=True)
def _lag_push(buf, cum, head, n, alpha, c_now):  # pragma: no cover
    """Append the newest scan (filter posterior ``alpha``, cumulative metres ``c_now``)."""
    cap, k_cls = buf.shape[0], buf.shape[1]
    s = (head + n) % cap
    for a in range(k_cls):
        for b in range(k_cls):
            buf[s, a, b] = 0.0
        buf[s, a, a] = alpha[a]
    cum[s] = c_now


@njit(cache=True)
def _lag_marginal(buf, s, out):  # pragma: no cover
    """Lagged posterior of the scan in slot ``s``: the row sums of its joint."""
    k_cls = buf.shape[1]
    total = 0.0
    for a in range(k_cls):
        v = 0.0
        for b in range(k_cls):
            v += buf[s, a, b]
        out[a] = v
        total += v
    for a in range(k_cls):
        out[a] /= total


@njit(cache=True)
def _lag_batch(emission, log_init, transmats, starts, dists, lag):  # pragma: no cover
    """Fixed-lag posteriors (M, K) and, per row, the last row (index into the sorted rows)
    it is conditioned on; rows grouped by run (``starts``), ``dists`` (M,) metres into each
    row (finite; ignored at a run's first row)."""
    m, k_cls = emission.shape
    out = np.empty((m, k_cls))
    upto = np.empty(m, dtype=np.int64)
    alpha = np.empty(k_cls)
    prev = np.empty(k_cls)
    buf = np.empty((max(m, 1), k_cls, k_cls))
    cum = np.empty(max(m, 1))
    cap = buf.shape[0]
    head = 0
    n = 0
    c_now = 0.0
    base = 0  # sorted row of the ring's slot 0 is base + slot (one run fills at most m slots)
    for t in range(m):
        first = starts[t] or t == 0
        if first:
            for i in range(n):  # the previous run ended: its pending rows are final
                s = (head + i) % cap
                _lag_marginal(buf, s, out[base + s])
                upto[base + s] = t - 1
            head = 0
            n = 0
            c_now = 0.0
            base = t
        else:
            c_now += dists[t]
            _lag_advance(buf, head, n, transmats[t], emission[t])
        _hmm_step(emission[t], log_init, transmats[t], prev, first, alpha)
        prev[:] = alpha
        _lag_push(buf, cum, head, n, alpha, c_now)
        n += 1
        while n > 0 and c_now - cum[head] >= lag:
            _lag_marginal(buf, head, out[base + head])
            upto[base + head] = t
            head = (head + 1) % cap
            n -= 1
    for i in range(n):
        s = (head + i) % cap
        _lag_marginal(buf, s, out[base + s])
        upto[base + s] = m - 1
    return out, upto


def lag_distances(steps: object, n_rows: int, unit: float | None) -> np.ndarray:
    """Metres (M,) driven into each row for the lag: ``steps`` where known, else ``unit``
    (the training scans' mean step, what the per-scan transition matrix stands for).

    Parameters
    ----------
    steps : array_like or None
        ``(M,)`` metres (>= 0, NaN unknown; None: all unknown).
    n_rows : int
        M.
    unit : float or None
        The training scans' mean step (m), or None.

    Returns
    -------
    ndarray
        ``(M,)`` metres.

    Raises
    ------
    ModelError
        When a step is unknown and there is no unit.
    """
    if steps is None:
        d = np.full(n_rows, np.nan)
    else:
        d = np.asarray(steps, dtype=np.float64)
        if d.shape != (n_rows,):
            raise ModelError(f"steps must have shape ({n_rows},) like the rows, got {d.shape}")
        if np.any(d < 0):
            raise ModelError("steps must be >= 0 metres (or NaN for unknown)")
    unknown = ~np.isfinite(d)
    if unknown.any():
        if unit is None or not (np.isfinite(unit) and unit > 0):
            raise ModelError(
                f"a lag in metres needs the metres between scans: {int(unknown.sum())} of "
                f"{n_rows} steps are unknown (no poses or odometry) and the model has no mean "
                f"training step to stand in for them"
            )
        d = np.where(unknown, float(unit), d)
    return np.ascontiguousarray(d)


def check_lag(lag_m: object) -> float:
    """A lag in metres: a number >= 0 (``inf``: condition on the whole run).

    Parameters
    ----------
    lag_m : object
        The lag given.

    Returns
    -------
    float
        The lag (m).
    """
    if isinstance(lag_m, bool) or not isinstance(lag_m, int | float | np.integer | np.floating):
        raise ModelError(f"lag_m must be a number of metres >= 0, got {lag_m!r}")
    lag = float(lag_m)
    if np.isnan(lag) or lag < 0:
        raise ModelError(f"lag_m must be a number of metres >= 0, got {lag_m!r}")
    return lag


def fixed_lag(
    emission: np.ndarray,
    transmat: np.ndarray,
    init: np.ndarray,
    runs: object = None,
    *,
    dists: np.ndarray,
    lag_m: float,
) -> np.ndarray:
    """Fixed-lag smoothed posteriors (M, K): row t conditioned on the scans of its run up to
    the first one at least ``lag_m`` metres later (the run's last scan if none is).
    ``lag_m = 0`` gives :func:`hmm_forward`; a lag longer than every run gives the
    forward-backward smoother.

    Parameters
    ----------
    emission : ndarray
        ``(M, K)``, as for :func:`hmm_forward`.
    transmat : ndarray
        ``(K, K)`` or ``(M, K, K)``, as for :func:`hmm_forward`.
    init : ndarray
        ``(K,)``, as for :func:`hmm_forward`.
    runs : array_like or None, default=None
        ``(M,)``, as for :func:`hmm_forward`.
    dists : ndarray
        ``(M,)`` the metres driven into each row (finite, >= 0; see :func:`lag_distances`).
    lag_m : float
        The lag (m, >= 0; ``inf``: condition on the whole run).

    Returns
    -------
    ndarray
        ``(M, K)`` lagged posteriors.
    """
    e = _check_mixture(emission)
    k_cls = e.shape[1]
    trans = check_transmat(transmat, e.shape[0], k_cls)
    log_init = _log_prior(init, k_cls)
    lag = check_lag(lag_m)
    d = np.asarray(dists, dtype=np.float64)
    if d.shape != (e.shape[0],) or not np.all(np.isfinite(d)) or np.any(d < 0):
        raise ModelError(f"dists must be ({e.shape[0]},) finite metres >= 0, got shape {d.shape}")
    codes = run_codes(runs, e.shape[0])
    order, starts = by_run(codes)
    post, _ = _lag_batch(
        np.ascontiguousarray(e[order]), log_init, per_row(trans, order), starts,
        np.ascontiguousarray(d[order]), lag,
    )  # fmt: skip
    out = np.empty_like(post)
    out[order] = post
    return out


class FixedLagBuffer:
    """The online side of :func:`fixed_lag`: the pending scans of one run.

    ``push(key, emission, transmat, alpha, dist)`` adds a scan (its emission (K,), the
    transition matrix (K, K) into it, its filter posterior ``alpha`` (K,) and the metres
    ``dist`` driven into it) and returns the scans that became final, oldest first, as
    ``(key, posterior (K,), metres of look-ahead)``; ``flush()`` returns every pending one
    (conditioned on all scans pushed) and starts a new run. ``key`` is anything the caller
    needs to tie a posterior to its scan (an index, a stamp). Same kernels as the batch, so
    the same numbers.

    Parameters
    ----------
    n_classes : int
        K.
    lag_m : float
        The lag (m, >= 0; ``inf``: every scan waits for :meth:`flush`).
    capacity : int, default=64
        Pending scans the buffer holds before it grows (it doubles when full).
    """

    def __init__(self, n_classes: int, lag_m: float, capacity: int = 64) -> None:
        self.lag_m = check_lag(lag_m)
        self._k = int(n_classes)
        self._buf = np.empty((max(int(capacity), 1), self._k, self._k))
        self._cum = np.empty(self._buf.shape[0])
        self._keys: deque[object] = deque()
        self._head = 0
        self._now = 0.0
        self._first = True  # the next push starts a run

    def __len__(self) -> int:
        return len(self._keys)

    def _grow(self) -> None:
        cap, n = self._buf.shape[0], len(self._keys)
        idx = (self._head + np.arange(n)) % cap
        buf = np.empty((2 * cap, self._k, self._k))
        cum = np.empty(2 * cap)
        buf[:n], cum[:n] = self._buf[idx], self._cum[idx]
        self._buf, self._cum, self._head = buf, cum, 0

    def push(
        self, key: object, emission: np.ndarray, transmat: np.ndarray, alpha: np.ndarray,
        dist: float,
    ) -> list[tuple[object, np.ndarray, float]]:  # fmt: skip
        """Add one scan; the scans now ``lag_m`` metres behind, oldest first.

        Parameters
        ----------
        key : object
            Whatever ties the posterior to its scan (an index, a stamp).
        emission : ndarray
            ``(K,)`` the scan's emission.
        transmat : ndarray
            ``(K, K)`` the transition matrix into it.
        alpha : ndarray
            ``(K,)`` its filter posterior.
        dist : float
            Metres driven into it (ignored at a run's first scan).

        Returns
        -------
        list of (key, ndarray, float)
            The scans that became final, oldest first, as ``(key, posterior (K,), metres of
            look-ahead)``.
        """
        n = len(self._keys)
        if not self._first:  # as the batch: metres count from the run's first scan on
            self._now += float(dist)
            _lag_advance(
                self._buf, self._head, n, np.ascontiguousarray(transmat, dtype=np.float64),
                np.ascontiguousarray(emission, dtype=np.float64),
            )  # fmt: skip
        self._first = False
        if n == self._buf.shape[0]:
            self._grow()
        _lag_push(
            self._buf, self._cum, self._head, n, np.ascontiguousarray(alpha, dtype=np.float64),
            self._now,
        )  # fmt: skip
        self._keys.append(key)
        out = []
        cap = self._buf.shape[0]
        while self._keys and self._now - self._cum[self._head] >= self.lag_m:
            out.append(self._pop(cap))
        return out

    def _pop(self, cap: int) -> tuple[object, np.ndarray, float]:
        p = np.empty(self._k)
        _lag_marginal(self._buf, self._head, p)
        ahead = self._now - float(self._cum[self._head])
        self._head = (self._head + 1) % cap
        return self._keys.popleft(), p, ahead

    def flush(self) -> list[tuple[object, np.ndarray, float]]:
        """Every pending scan, oldest first (the run ended); the next push starts a run."""
        cap = self._buf.shape[0]
        out = [self._pop(cap) for _ in range(len(self._keys))]
        self._head = 0
        self._now = 0.0
        self._first = True
        return out
