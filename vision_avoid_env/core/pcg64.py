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


@njit(cache=True)
def next_raw(stream) -> np.uint64:
    """Step the state (``s * M + inc`` modulo ``2^128``) and return the 64-bit output."""
    cols = np.zeros(4, dtype=np.uint64)
    for i in range(4):
        for j in range(4 - i):
            p = stream[i] * _MULTIPLIER[j]  # < 2^64: 32-bit limbs
            cols[i + j] += p & _M32
            if i + j < 3:
                cols[i + j + 1] += p >> _S32
    carry = np.uint64(0)
    for k in range(4):
        v = cols[k] + stream[4 + k] + carry
        stream[k] = v & _M32
        carry = v >> _S32
    hi = (stream[3] << _S32) | stream[2]
    lo = (stream[1] << _S32) | stream[0]
    x = hi ^ lo
    rot = stream[3] >> np.uint64(26)  # the state's top six bits
    if rot == np.uint64(0):
        return x
    return (x >> rot) | ((x << (np.uint64(64) - rot)) & np.uint64(0xFFFFFFFFFFFFFFFF))


@njit(cache=True)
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
