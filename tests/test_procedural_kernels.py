"""The procedural generator's kernels reproduce NumPy's draws and CPython's hypot bit for bit, and a
seed's scenario stays the one recorded for the ids' version (-v1)."""

import hashlib
import math

import numpy as np
import pytest

from vision_avoid_env.config import make_config
from vision_avoid_env.core import pcg64
from vision_avoid_env.core.quintic import chord_length
from vision_avoid_env.scenarios import procedural_scenario


@pytest.mark.parametrize("seed", range(40))
def test_stream_draws_equal_numpys_and_hand_the_state_back(seed):
    ours, numpy_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    stream = pcg64.stream_of(ours)
    got = [pcg64.bounded(stream, 1, 5), pcg64.bounded(stream, 3, 4)]
    got += [pcg64.uniform(stream, -math.pi, math.pi) for _ in range(5)]
    got += [pcg64.next_double(stream) for _ in range(3)]
    got += [pcg64.bounded(stream, 0, 40) for _ in range(7)]
    pcg64.restore(ours, stream)
    want = [numpy_rng.integers(1, 5), numpy_rng.integers(3, 4)]
    want += list(numpy_rng.uniform(-math.pi, math.pi, size=5)) + list(numpy_rng.random(3))
    want += list(numpy_rng.integers(0, 40, size=7))
    assert got == [type(g)(w) for g, w in zip(got, want, strict=True)]
    # the state (the buffered half of a 32-bit draw included) continues as NumPy's
    assert ours.integers(0, 9) == numpy_rng.integers(0, 9)
    assert ours.random() == numpy_rng.random()


@pytest.mark.parametrize("delta", [0, 1, 2, 3, 255, 768, 3 * 4 * 256, 123_457])
def test_advance_skips_draws_as_random_does_keeping_the_buffer(delta):
    ours, numpy_rng = np.random.default_rng(delta), np.random.default_rng(delta)
    ours.integers(0, 7)  # a buffered half of a 32-bit draw
    numpy_rng.integers(0, 7)
    stream = pcg64.stream_of(ours)
    pcg64.advance(stream, delta)
    pcg64.restore(ours, stream)
    numpy_rng.random(delta)  # (PCG64.advance would also clear the buffered half)
    assert ours.bit_generator.state == numpy_rng.bit_generator.state
    raw = np.random.default_rng(delta).bit_generator.random_raw(50)
    stream = pcg64.stream_of(np.random.default_rng(delta))
    assert [pcg64.next_raw(stream) for _ in range(50)] == raw.tolist()


def test_ndtri_is_scipys_bit_for_bit():
    from scipy.special import ndtri as scipy_ndtri

    from vision_avoid_env.core.noise import HALF_ULP, ndtri

    rng = np.random.default_rng(0)
    u = np.concatenate(
        [rng.random(20_000), rng.random(2_000) * 1e-13, 1.0 - rng.random(2_000) * 1e-12]
    )
    u = np.concatenate([u + HALF_ULP, [HALF_ULP, 0.5, 1.0 - 2.0**-53 + HALF_ULP]])
    assert [ndtri(v) for v in u.tolist()] == scipy_ndtri(u).tolist()
    assert ndtri(0.0) == -math.inf and ndtri(1.0) == math.inf and math.isnan(ndtri(1.5))


@pytest.mark.parametrize("model", ["none", "uniform", "gaussian"])
def test_a_block_of_camera_numbers_is_numpys_random_block(model):
    from scipy.special import ndtri as scipy_ndtri

    from vision_avoid_env.camera import FRAMES_PER_DRAW, draw_frame_uniforms

    rng, level, h = np.random.default_rng(5), 0.05, 2.0**-54
    block = draw_frame_uniforms(rng, 3, model, level)
    want = np.random.default_rng(5).random((FRAMES_PER_DRAW, 3, 3))
    if model == "uniform":  # the definition in NumPy operations
        want[:, :2] = want[:, :2] * (2.0 * level) + (1.0 - level + 2.0 * level * h)
    elif model == "gaussian":
        want[:, :2] = scipy_ndtri(want[:, :2] + h) * level + 1.0
    np.testing.assert_array_equal(block, want)
    assert rng.random() == np.random.default_rng(5).random(3 * 3 * FRAMES_PER_DRAW + 1)[-1]


@pytest.mark.parametrize("kind", ["periodic", "markov"])
def test_initial_drop_out_states_are_numpys_draws(kind):
    from vision_avoid_env.dropout import make_dropout

    model = make_dropout(kind, 0.05)
    rng = np.random.default_rng(11)
    rng.integers(0, 3)  # a buffered half
    got = model.initial_state(rng, 6)
    numpy_rng = np.random.default_rng(11)
    numpy_rng.integers(0, 3)
    if kind == "periodic":
        want = numpy_rng.integers(0, model.frames_per_period, size=6)
    else:
        want = numpy_rng.random(6) < model.loss_fraction
    assert got.tolist() == want.astype(np.int64).tolist()
    assert rng.bit_generator.state == numpy_rng.bit_generator.state


def test_a_non_pcg64_generator_is_refused():
    with pytest.raises(ValueError, match="PCG64"):
        pcg64.stream_of(np.random.Generator(np.random.MT19937(0)))


def test_chord_length_is_cpythons_hypot():
    rng = np.random.default_rng(0)
    for scale in (1e-3, 1.0, 30.0, 1e6):
        xy = rng.uniform(-scale, scale, (4000, 2))
        assert all(chord_length(x, y) == math.hypot(x, y) for x, y in xy)
    assert chord_length(0.0, 0.0) == 0.0 and chord_length(-3.0, 4.0) == 5.0


def _digest(cfg, seeds):
    h = hashlib.sha256()
    for seed in seeds:
        rng = np.random.default_rng(seed)
        for _ in range(2):  # consecutive scenarios of one generator: the state carries over
            sc = procedural_scenario(rng, cfg.scenario, cfg.task, cfg.robot.radius)
            p = sc.path
            for a in (p.x, p.y, p.psi, p.kappa, p.s, sc.centres, sc.radii):
                h.update(np.ascontiguousarray(a).tobytes())
            oversize = tuple(int(i) for i in sc.oversize)  # (whatever the integers' type)
            h.update(repr((p.ds, p.length, oversize, sc.name)).encode())
        h.update(np.float64(rng.random()).tobytes())
    return h.hexdigest()


#: Digests of the generator's scenarios over seeds 0..2999 (the ids' version -v1): the default
#: config, and one with 0 to 8 obstacles, oversize ones, sharp turns and short chords (retries).
#: Recorded with the generator of 2026-12-22 in this venv (NumPy 2.4.6, x86-64 without AVX-512):
#: another platform may round the last bits of the trigonometry differently (libm or NumPy's SIMD
#: loops), and then these digests differ.
RECORDED = {
    "default": "06d3f7b3279be4225bf7bf6c23d295e4c002562bd86315bf83e0029522852c4f",
    "busy": "2017197432705a3b3826e76560ea82179b99445139e47e2b4f1360828f6aa378",
}
BUSY = {
    "n_obstacles_min": 0,
    "n_obstacles_max": 8,
    "oversize_probability": 0.3,
    "max_turn_deg": 80.0,
    "segment_length_min": 3.0,
}


@pytest.mark.slow
@pytest.mark.parametrize("name", RECORDED)
def test_scenarios_of_3000_seeds_are_those_recorded(name):
    cfg = make_config(scenario=BUSY) if name == "busy" else make_config()
    assert _digest(cfg, range(3000)) == RECORDED[name]
