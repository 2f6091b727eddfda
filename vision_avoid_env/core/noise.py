"""The camera's random numbers: each frame's draws from the episode's camera stream, and the
noise model that turns uniforms into multiplicative factors ``1 + e``.

A frame with ``n`` obstacles draws ``3 n`` doubles (``Generator.random``'s, from
:mod:`~vision_avoid_env.core.pcg64`) in the order of a ``(3, n)`` array: the noise factors of
``alpha`` (row 0) and ``beta`` (row 1), then the drop-out uniforms (row 2), whatever is visible and
whatever the models (:func:`frame_uniforms`). The noise model (:func:`noise_factor`, codes of
:data:`NOISE_CODES`): ``"uniform"`` ``1 + level (2 (u + h) - 1)`` and ``"gaussian"``
``1 + level ndtri(u + h)`` (``h`` half the spacing of the uniforms, so that ``u + h`` lies in the
open interval (0, 1)); ``"none"`` leaves ``u`` as is (the camera then skips the noise).
:func:`ndtri` is Cephes' inverse normal CDF, the routine behind ``scipy.special.ndtri``, with its
operations in its order, so the factors are SciPy's bit for bit.
"""

from __future__ import annotations

import math

from numba import njit

from .pcg64 import next_double

#: Noise models as codes (module-level integers, which numba compiles as constants).
NO_NOISE, UNIFORM, GAUSSIAN = range(3)
NOISE_CODES = {"none": NO_NOISE, "uniform": UNIFORM, "gaussian": GAUSSIAN}
#: Half the spacing of ``Generator.random`` outputs: shifts them to the open interval (0, 1).
HALF_ULP = 2.0**-54


def noise_parameters(model: str, level: float) -> tuple[int, float, float]:
    """``(code, scale, shift)`` of a noise model: the factor is ``u scale + shift`` (uniform,
    ``scale = 2 level``, ``shift = 1 - level + 2 level h``) or ``ndtri(u + h) scale + shift``
    (gaussian, ``scale = level``, ``shift = 1``); ValueError for an unknown model."""
    if model not in NOISE_CODES:
        raise ValueError(f"unknown noise model {model!r}; expected one of {tuple(NOISE_CODES)}")
    if model == "uniform":
        return UNIFORM, 2.0 * level, 1.0 - level + 2.0 * level * HALF_ULP
    if model == "gaussian":
        return GAUSSIAN, level, 1.0
    return NO_NOISE, 1.0, 0.0


# Cephes ndtri's rational approximations (highest power first).
_P0 = (
    -5.99633501014107895267e1, 9.80010754185999661536e1, -5.66762857469070293439e1,
    1.39312609387279679503e1, -1.23916583867381258016e0,
)  # fmt: skip
_Q0 = (
    1.95448858338141759834e0, 4.67627912898881538453e0, 8.63602421390890590575e1,
    -2.25462687854119370527e2, 2.00260212380060660359e2, -8.20372256168333339912e1,
    1.59056225126211695515e1, -1.18331621121330003142e0,
)  # fmt: skip
_P1 = (
    4.05544892305962419923e0, 3.15251094599893866154e1, 5.71628192246421288162e1,
    4.40805073893200834700e1, 1.46849561928858024014e1, 2.18663306850790267539e0,
    -1.40256079171354495875e-1, -3.50424626827848203418e-2, -8.57456785154685413611e-4,
)  # fmt: skip
_Q1 = (
    1.57799883256466749731e1, 4.53907635128879210584e1, 4.13172038254672030440e1,
    1.50425385692907503408e1, 2.50464946208309415979e0, -1.42182922854787788574e-1,
    -3.80806407691578277194e-2, -9.33259480895457427372e-4,
)  # fmt: skip
_P2 = (
    3.23774891776946035970e0, 6.91522889068984211695e0, 3.93881025292474443415e0,
    1.33303460815807542389e0, 2.01485389549179081538e-1, 1.23716634817820021358e-2,
    3.01581553508235416007e-4, 2.65806974686737550832e-6, 6.23974539184983293730e-9,
)  # fmt: skip
_Q2 = (
    6.02427039364742014255e0, 3.67983563856160859403e0, 1.37702099489081330271e0,
    2.16236993594496635890e-1, 1.34204006088543189037e-2, 3.28014464682127739104e-4,
    2.89247864745380683936e-6, 6.79019408009981274425e-9,
)  # fmt: skip
_EXPM2 = 0.13533528323661269189  # exp(-2)
_S2PI = 2.50662827463100050242  # sqrt(2 pi)


@njit(cache=True)
def _polevl(x, coefficients):
    """Cephes' ``polevl``: the polynomial of ``coefficients`` (highest power first) at ``x``."""
    out = coefficients[0]
    for k in range(1, len(coefficients)):
        out = out * x + coefficients[k]
    return out


@njit(cache=True)
def _p1evl(x, coefficients):
    """Cephes' ``p1evl``: as :func:`_polevl` with a leading coefficient 1 left out."""
    out = x + coefficients[0]
    for k in range(1, len(coefficients)):
        out = out * x + coefficients[k]
    return out


@njit(cache=True)
def ndtri(y0: float) -> float:
    """The inverse of the standard normal CDF at ``y0`` in (0, 1) (Cephes' ``ndtri``)."""
    if y0 <= 0.0:
        return -math.inf if y0 == 0.0 else math.nan
    if y0 >= 1.0:
        return math.inf if y0 == 1.0 else math.nan
    y, lower = y0, True
    if y > 1.0 - _EXPM2:
        y, lower = 1.0 - y, False
    if y > _EXPM2:
        y = y - 0.5
        y2 = y * y
        x = y + y * (y2 * _polevl(y2, _P0) / _p1evl(y2, _Q0))
        return x * _S2PI
    x = math.sqrt(-2.0 * math.log(y))
    x0 = x - math.log(x) / x
    z = 1.0 / x
    if x < 8.0:  # y > exp(-32)
        x1 = z * _polevl(z, _P1) / _p1evl(z, _Q1)
    else:
        x1 = z * _polevl(z, _P2) / _p1evl(z, _Q2)
    x = x0 - x1
    return -x if lower else x


@njit(cache=True)
def noise_factor(u: float, model: int, scale: float, shift: float) -> float:
    """The multiplicative factor ``1 + e`` of a uniform ``u`` on [0, 1) (module docstring;
    ``scale`` and ``shift`` from :func:`noise_parameters`)."""
    if model == UNIFORM:
        return u * scale + shift
    if model == GAUSSIAN:
        return ndtri(u + HALF_ULP) * scale + shift
    return u


@njit(cache=True)
def noise_factors_into(u, model: int, scale: float, shift: float) -> None:
    """:func:`noise_factor` of every entry of the 1-d array ``u``, in place."""
    for k in range(u.shape[0]):
        u[k] = noise_factor(u[k], model, scale, shift)


@njit(cache=True, inline="always")
def frame_uniforms(stream, n: int, model: int, scale: float, shift: float, u, i: int) -> None:
    """One frame's ``3 n`` numbers from the camera ``stream`` into ``u[i, :, :n]`` (``u``
    (N, 3, n_max)): rows 0 and 1 the noise factors of ``alpha`` and ``beta``, row 2 the drop-out
    uniforms."""
    for row in range(3):
        for j in range(n):
            v = next_double(stream)
            u[i, row, j] = noise_factor(v, model, scale, shift) if row < 2 else v
