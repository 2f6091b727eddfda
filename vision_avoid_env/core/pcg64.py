"""NumPy's PCG64 stream inside the kernels: the draws of ``numpy.random.Generator``, bit for bit.

A kernel that draws (the procedural scenario generator) receives the state of the episode's
generator as a small uint64 array (:func:`stream_of`) and hands it back when done
(:func:`restore`), so that the generator continues exactly as if NumPy had made the draws. Passing
the ``Generator`` itself into a kernel would do the same but costs numba several microseconds per
call to unbox, more than a whole scenario draw.

PCG64 (O'Neill's XSL-RR 128/64, NumPy's default bit generator) steps its 128-bit state
``s <- s * M + inc`` and outputs ``rotr64(hi(s) ^ lo(s), s >> 122)``. The 128-bit arithmetic is
done on four 32-bit limbs so that no operation overflows 64 bits (the kernels also run as plain
Python under ``NUMBA_DISABLE_JIT=1``). On top of the raw 64-bit outputs, as NumPy computes them:

* :func:`next_double`: ``(raw >> 11) 2^-53`` (``Generator.random``);
* :func:`uniform`: ``low + (high - low) next_double`` (``Generator.uniform``);
* :func:`next_uint32`: the low half of a raw output, the high half kept for the next call
  (PCG64's ``has_uint32`` buffer, part of the generator's state);
* :func:`bounded`: ``low + `` Lemire's multiply-and-reject on :func:`next_uint32`
  (``Generator.integers(low, high)`` for a range below ``2^32``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: The stream array: four 32-bit limbs of the state (least significant first), four of the
#: increment, then ``has_uint32`` and the buffered ``uinteger``.
N_STREAM = 10
HAS_UINT32, UINTEGER = 8, 9
_M32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)
#: PCG64's 128-bit multiplier in 32-bit limbs, least significant first.
_MULTIPLIER = np.array(
    [(0x2360ED051FC65DA44385DF649FCCF645 >> (32 * k)) & 0xFFFFFFFF for k in range(4)],
    dtype=np.uint64,
)
_TO_DOUBLE = 1.0 / 9007199254740992.0


def stream_of(rng: np.random.Generator) -> np.ndarray:
    """The state of ``rng`` (a PCG64 ``Generator``) as a stream array; ValueError otherwise."""
    state = rng.bit_generator.state
    if state["bit_generator"] != "PCG64":
        raise ValueError(
            f"the procedural generator draws from a PCG64 generator, got {state['bit_generator']}"
        )
    pair = state["state"]
    limbs = pair["state"].to_bytes(16, "little") + pair["inc"].to_bytes(16, "little")
    out = np.empty(N_STREAM, dtype=np.uint64)
    out[:8] = np.frombuffer(limbs, dtype="<u4")
    out[HAS_UINT32], out[UINTEGER] = state["has_uint32"], state["uinteger"]
    return out


def restore(rng: np.random.Generator, stream: np.ndarray) -> None:
    """Set ``rng``'s state to the stream array's (after a kernel drew from it)."""
    limbs = stream[:8].astype("<u4").tobytes()
    rng.bit_generator.state = {
        "bit_generator": "PCG64",
        "state": {
            "state": int.from_bytes(limbs[:16], "little"),
            "inc": int.from_bytes(limbs[16:], "little"),
        },
        "has_uint32": int(stream[HAS_UINT32]),
        "uinteger": int(stream[UINTEGER]),
    }


#: The multiplier's limbs as scalars (numba compiles module-level scalars as constants).
_MUL0, _MUL1, _MUL2, _MUL3 = (np.uint64(v) for v in _MULTIPLIER)
_ONE = np.uint64(1)


@njit(cache=True)
def mul_add(a0, a1, a2, a3, b0, b1, b2, b3, c0, c1, c2, c3):
    """``a b + c`` modulo ``2^128`` on 32-bit limbs (least significant first), as four limbs.

    Every partial product of two limbs is below ``2^64`` and every column sum below ``2^40``,
    so nothing overflows 64 bits (also as plain Python on NumPy scalars)."""
    p00, p01, p10 = a0 * b0, a0 * b1, a1 * b0
    p02, p11, p20 = a0 * b2, a1 * b1, a2 * b0
    col0 = (p00 & _M32) + c0
    col1 = (p00 >> _S32) + (p01 & _M32) + (p10 & _M32) + c1 + (col0 >> _S32)
    col2 = (
        (p01 >> _S32) + (p10 >> _S32) + (p02 & _M32) + (p11 & _M32) + (p20 & _M32) + c2
        + (col1 >> _S32)
    )  # fmt: skip
    col3 = (
        (p02 >> _S32) + (p11 >> _S32) + (p20 >> _S32) + ((a0 * b3) & _M32) + ((a1 * b2) & _M32)
        + ((a2 * b1) & _M32) + ((a3 * b0) & _M32) + c3 + (col2 >> _S32)
    )  # fmt: skip
    return col0 & _M32, col1 & _M32, col2 & _M32, col3 & _M32


@njit(cache=True, inline="always")
def next_raw(stream) -> np.uint64:
    """Step the state (``s * M + inc`` modulo ``2^128``) and return the 64-bit output."""
    s0, s1, s2, s3 = mul_add(
        stream[0], stream[1], stream[2], stream[3], _MUL0, _MUL1, _MUL2, _MUL3,
        stream[4], stream[5], stream[6], stream[7],
    )  # fmt: skip
    stream[0], stream[1], stream[2], stream[3] = s0, s1, s2, s3
    x = ((s3 << _S32) | s2) ^ ((s1 << _S32) | s0)
    rot = s3 >> np.uint64(26)  # the state's top six bits
    if rot == np.uint64(0):
        return x
    return (x >> rot) | ((x << (np.uint64(64) - rot)) & np.uint64(0xFFFFFFFFFFFFFFFF))


@njit(cache=True)
def advance(stream, delta: int) -> None:
    """Move the state ``delta >= 0`` steps on in ``O(log delta)``: where ``delta`` draws of
    ``Generator.random`` leave it (the LCG's ``delta``-fold map ``s -> A s + C``, by squaring:
    Brown's jump-ahead). The buffered 32-bit half is kept, as those draws keep it
    (``PCG64.advance`` would clear it)."""
    zero = np.uint64(0)
    a0, a1, a2, a3 = _ONE, zero, zero, zero  # A
    c0, c1, c2, c3 = zero, zero, zero, zero  # C
    m0, m1, m2, m3 = _MUL0, _MUL1, _MUL2, _MUL3  # the map of 2^k steps: s -> m s + p
    p0, p1, p2, p3 = stream[4], stream[5], stream[6], stream[7]
    while delta > 0:
        if delta & 1:
            a0, a1, a2, a3 = mul_add(a0, a1, a2, a3, m0, m1, m2, m3, zero, zero, zero, zero)
            c0, c1, c2, c3 = mul_add(c0, c1, c2, c3, m0, m1, m2, m3, p0, p1, p2, p3)
        p0, p1, p2, p3 = mul_add(m0, m1, m2, m3, p0, p1, p2, p3, p0, p1, p2, p3)
        m0, m1, m2, m3 = mul_add(m0, m1, m2, m3, m0, m1, m2, m3, zero, zero, zero, zero)
        delta >>= 1
    s = mul_add(
        a0, a1, a2, a3, stream[0], stream[1], stream[2], stream[3], c0, c1, c2, c3
    )  # fmt: skip
    stream[0], stream[1], stream[2], stream[3] = s


@njit(cache=True, inline="always")
def next_double(stream) -> float:
    """``Generator.random()``: a double on [0, 1) from the top 53 bits of a raw output."""
    return float(next_raw(stream) >> np.uint64(11)) * _TO_DOUBLE


@njit(cache=True)
def uniform(stream, low: float, high: float) -> float:
    """``Generator.uniform(low, high)``."""
    return low + (high - low) * next_double(stream)


@njit(cache=True)
def next_uint32(stream) -> np.uint64:
    """PCG64's 32-bit draw: the buffered high half if there is one, else a raw output's low half."""
    if stream[HAS_UINT32]:
        stream[HAS_UINT32] = 0
        return stream[UINTEGER]
    raw = next_raw(stream)
    stream[HAS_UINT32] = 1
    stream[UINTEGER] = raw >> _S32
    return raw & _M32


@njit(cache=True)
def bounded(stream, low: int, high: int) -> int:
    """``Generator.integers(low, high)`` (int64, ``0 < high - low <= 2^32``); ``low`` when the
    range holds one value (NumPy draws nothing then)."""
    span = high - 1 - low  # NumPy's inclusive range
    if span == 0:
        return low
    if span == 0xFFFFFFFF:
        return low + int(next_uint32(stream))
    excl = np.uint64(span + 1)
    m = next_uint32(stream) * excl
    leftover = m & _M32
    if leftover < excl:
        threshold = (np.uint64(0xFFFFFFFF) - np.uint64(span)) % excl
        while leftover < threshold:
            m = next_uint32(stream) * excl
            leftover = m & _M32
    return low + int(m >> _S32)
