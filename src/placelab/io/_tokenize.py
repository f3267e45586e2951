"""Fast tokenizer for text logs: whitespace-separated tokens of many lines, parsed to float64.

One pass over a block of bytes (numba) gives, per line, its start, length, first token and
token count, a tag code (which of :data:`TAGS` its first token is), and per token its value
and a status: 0 = not a plain decimal number (or one the fast path does not parse exactly),
1 = a number, 2 = a whole number (digits with an optional sign). Only decimals with at most 15
significant digits and a power of ten within 1e+-22 are parsed (Clinger's fast path: one exact
product or quotient of two exact doubles, so the result is correctly rounded, bit for bit what
``float()`` gives); everything else (``nan``, ``inf``, long mantissas, junk) has status 0 and is
left to the caller's exact per-line parser.
"""

from __future__ import annotations

import numba as nb
import numpy as np

#: Tags the tokenizer recognises (tag code = position); ``#...`` = COMMENT, no token = BLANK.
TAGS = (
    "FLASER",
    "RLASER",
    "ROBOTLASER1",
    "ROBOTLASER2",
    "RAWLASER1",
    "RAWLASER2",
    "ODOM",
    "VERTEX2",
    "EDGE2",
    "PARAM",
)
COMMENT = len(TAGS)
BLANK = COMMENT + 1
OTHER = COMMENT + 2

_TAG_BYTES = np.frombuffer("".join(TAGS).encode(), dtype=np.uint8).copy()
_TAG_OFFSETS = np.cumsum([0] + [len(t) for t in TAGS]).astype(np.int64)
_POW10 = np.array([10.0**k for k in range(23)])


# byte classes: 0 other, 1 blank (space, tab, CR, VT, FF), 2 newline, 3 digit
_CLASS = np.zeros(256, dtype=np.uint8)
_CLASS[[32, 9, 13, 11, 12]] = 1
_CLASS[10] = 2
_CLASS[48:58] = 3
_EXACT = np.uint64(2**53)  # mantissas up to this are exact doubles


@nb.njit(cache=True, nogil=True)
def _tokenize(buf, cls, pow10, tag_bytes, tag_offsets, want):  # pragma: no cover
    n = buf.shape[0]
    cap = 1
    for i in range(n):
        if buf[i] == 10:
            cap += 1
    line_start = np.empty(cap, np.int64)
    line_len = np.empty(cap, np.int64)
    line_tok0 = np.empty(cap, np.int64)
    line_ntok = np.empty(cap, np.int64)
    line_tag = np.empty(cap, np.int64)
    tcap = n // 2 + 2
    vals = np.empty(tcap, np.float64)
    status = np.empty(tcap, np.uint8)
    slow = np.empty(tcap + 1, np.int64)  # tokens of status 0 before each token
    slow[0] = 0
    n_tags = tag_offsets.shape[0] - 1
    nl = 0
    nt = 0
    n_slow = 0
    i = 0
    while i < n:
        ls = i
        line_start[nl] = ls
        line_tok0[nl] = nt
        k = 0
        while i < n:
            c = cls[buf[i]]
            if c == 2:
                break
            if c == 1:
                i += 1
                continue
            ts = i
            j = i
            neg = False
            if buf[j] == 45 or buf[j] == 43:
                neg = buf[j] == 45
                j += 1
            mant = np.uint64(0)
            nd = 0
            exp10 = 0
            while j < n and cls[buf[j]] == 3:
                mant = mant * np.uint64(10) + np.uint64(buf[j] - 48)
                nd += 1
                j += 1
            n_int = nd
            whole = True
            if j < n and buf[j] == 46:
                whole = False
                j += 1
                while j < n and cls[buf[j]] == 3:
                    mant = mant * np.uint64(10) + np.uint64(buf[j] - 48)
                    nd += 1
                    j += 1
                exp10 = n_int - nd
            ok = nd > 0 and nd <= 19
            if nd > 0 and j < n and (buf[j] == 101 or buf[j] == 69):
                whole = False
                j += 1
                eneg = False
                if j < n and (buf[j] == 45 or buf[j] == 43):
                    eneg = buf[j] == 45
                    j += 1
                e = 0
                has_e = False
                while j < n and cls[buf[j]] == 3:
                    if e < 100000:
                        e = e * 10 + (buf[j] - 48)
                    has_e = True
                    j += 1
                if not has_e:
                    ok = False
                exp10 += -e if eneg else e
            end = j
            while end < n:
                c = cls[buf[end]]
                if c == 1 or c == 2:
                    break
                end += 1
                ok = False
            st = 0
            v = np.nan
            if ok and mant <= _EXACT:
                if mant == 0:
                    v = 0.0
                    st = 1
                elif -22 <= exp10 <= 22:
                    v = float(mant)
                    v = v / pow10[-exp10] if exp10 < 0 else v * pow10[exp10]
                    st = 1
                if st == 1:
                    if neg:
                        v = -v
                    if whole:
                        st = 2
            if k == 0:
                tag = -1
                if buf[ts] == 35:
                    tag = n_tags  # COMMENT
                else:
                    for t in range(n_tags):
                        a = tag_offsets[t]
                        b = tag_offsets[t + 1]
                        if b - a == end - ts:
                            same = True
                            for q in range(b - a):
                                if buf[ts + q] != tag_bytes[a + q]:
                                    same = False
                                    break
                            if same:
                                tag = t
                                break
                    if tag < 0:
                        tag = n_tags + 2  # OTHER
                line_tag[nl] = tag
                if want[tag] == 0:  # a line the caller does not need: skip its tokens
                    vals[nt] = v
                    status[nt] = st
                    if st == 0:
                        n_slow += 1
                    nt += 1
                    slow[nt] = n_slow
                    k = 1
                    i = end
                    while i < n and buf[i] != 10:
                        i += 1
                    break
            vals[nt] = v
            status[nt] = st
            if st == 0:
                n_slow += 1
            nt += 1
            slow[nt] = n_slow
            k += 1
            i = end
        if k == 0:
            line_tag[nl] = n_tags + 1  # BLANK
        line_len[nl] = i - ls
        line_ntok[nl] = k
        nl += 1
        i += 1
    return (
        line_start[:nl],
        line_len[:nl],
        line_tok0[:nl],
        line_ntok[:nl],
        line_tag[:nl],
        vals[:nt],
        status[:nt],
        slow[: nt + 1],
    )


_ALL = np.ones(OTHER + 1, dtype=np.uint8)


def tokenize(
    data: bytes,
    want: np.ndarray | None = None,
) -> tuple[
    np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray
]:
    """Tokenize ``data`` (whole lines, ``\\n``-separated; a last line without ``\\n`` counts).

    Returns ``(line_start, line_len, line_tok0, line_ntok, line_tag, values, status)``: per line
    its byte offset and length, the index of its first token and the number of tokens, its tag
    code (:data:`TAGS` position, :data:`COMMENT`, :data:`BLANK` or :data:`OTHER`); per token
    its float64 value (NaN when status is 0) and status (0 / 1 / 2, see the module doc); and
    ``slow[k]`` = the number of status-0 tokens before token ``k`` (length tokens + 1), so
    whether tokens ``a..b-1`` are all numbers is ``slow[b] == slow[a]``. An empty ``data`` has
    no lines. ``want`` (uint8 per tag code, default all 1): lines whose tag code has 0 are
    only located and tagged, their tokens after the tag are not read (``line_ntok`` 1).
    """
    buf = np.frombuffer(data, dtype=np.uint8)
    mask = _ALL if want is None else want
    return _tokenize(buf, _CLASS, _POW10, _TAG_BYTES, _TAG_OFFSETS, mask)
