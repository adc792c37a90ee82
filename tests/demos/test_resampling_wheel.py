"""Tests of the resampling wheel demo (no browser): its spins and its widget.

A spin of the wheel must be the resampler's draws for the documented generator
(``np.random.default_rng(seed + spin)``), its counts their ``bincount``.
"""

from __future__ import annotations

import numpy as np
import pytest

from labkit.demos import ResamplingWheel, ResamplingWheelWidget, resampling_wheel_demo
from solutions import particle_filter as pf

WEIGHTS = np.random.default_rng(5).dirichlet(np.ones(15))


@pytest.mark.parametrize("resampler", [pf.resampling_wheel, pf.low_variance_resample])
def test_each_spin_is_the_resamplers_draw_for_its_generator(resampler) -> None:
    wheel = ResamplingWheel(WEIGHTS, resampler, seed=7)
    for k in range(3):
        got = wheel.spin()
        expected = resampler(WEIGHTS / WEIGHTS.sum(), np.random.default_rng(7 + k))
        np.testing.assert_array_equal(got, expected)
        np.testing.assert_array_equal(wheel.counts(), np.bincount(expected, minlength=15))
    assert wheel.spins == 3


def test_wheel_normalises_the_weights_it_is_given() -> None:
    seen = []

    def record(weights, rng):
        seen.append(weights)
        return np.arange(len(weights))

    ResamplingWheel([2.0, 6.0, 2.0], record).spin()
    np.testing.assert_allclose(seen[0], [0.2, 0.6, 0.2])


@pytest.mark.parametrize(
    "weights", [[], [[0.5, 0.5]], [0.0, 0.0], [0.5, np.nan], [0.6, -0.1, 0.5]], ids=str
)
def test_wheel_rejects_bad_weights(weights) -> None:
    with pytest.raises(ValueError, match="weights"):
        ResamplingWheel(weights, pf.resampling_wheel)


def test_wheel_rejects_indices_out_of_range_and_floats() -> None:
    with pytest.raises(ValueError, match="outside"):
        ResamplingWheel([0.5, 0.5], lambda w, rng: np.array([0, 2])).spin()
    with pytest.raises(ValueError, match="integer indices"):
        ResamplingWheel([0.5, 0.5], lambda w, rng: np.array([0.0, 1.0])).spin()


def test_wheel_widget_steps_through_the_draws_and_spins_again() -> None:
    box = resampling_wheel_demo(
        WEIGHTS, pf.resampling_wheel, others={"low variance": pf.low_variance_resample}
    )
    demo = box.demo
    assert isinstance(demo, ResamplingWheelWidget)
    assert demo.wheel.spins == 1 and demo.frames == 1
    demo.draw_slider.value = 3
    assert demo.frames == 2
    demo.spin_again.click()
    assert demo.wheel.spins == 2
    demo.choice.value = "low variance"
    assert demo.wheel.resampler is pf.low_variance_resample
    expected = pf.low_variance_resample(WEIGHTS / WEIGHTS.sum(), np.random.default_rng(2))
    np.testing.assert_array_equal(demo.wheel.indices, expected)
    counts, nw = demo.wheel.counts(), 15 * WEIGHTS / WEIGHTS.sum()
    assert np.all((np.floor(nw) <= counts) & (counts <= np.ceil(nw)))  # table 4.4's bound


def test_wheel_widget_with_a_stub_says_so() -> None:
    def resampling_wheel(weights, rng):
        raise NotImplementedError

    demo = ResamplingWheelWidget(ResamplingWheel(WEIGHTS, resampling_wheel))
    assert demo.wheel.indices is None and demo.frames == 1
    assert demo.wheel.counts().sum() == 0
