"""Tests of labkit.demos.controls: the demos' sliders."""

from __future__ import annotations

import ipywidgets
import pytest

from labkit.demos.controls import slider


def test_an_integer_step_makes_an_int_slider_and_a_float_step_a_float_slider() -> None:
    whole = slider("scan", 5, 1, 20)
    assert isinstance(whole, ipywidgets.IntSlider)
    assert (whole.description, whole.value, whole.min, whole.max, whole.step) == (
        "scan",
        5,
        1,
        20,
        1,
    )
    part = slider("p_occ", 0.7, 0.51, 0.99, 0.01)
    assert isinstance(part, ipywidgets.FloatSlider)
    assert (part.value, part.min, part.max, part.step) == (0.7, 0.51, 0.99, 0.01)


@pytest.mark.parametrize(("value", "shown"), [(-3.0, 0.5), (0.5, 0.5), (7.25, 7.25), (80.0, 50.0)])
def test_the_start_is_clipped_into_the_range(value: float, shown: float) -> None:
    assert slider("clamp", value, 0.5, 50.0, 0.25).value == shown


def test_live_follows_the_drag_and_not_live_sends_finished_changes_only() -> None:
    assert slider("x1", 0, -5, 5).continuous_update is True
    assert slider("particles", 600, 50, 5000, 50, live=False).continuous_update is False


def test_more_traits_pass_through() -> None:
    s = slider(
        "α1", 0.05, 0.0, 1.0, 0.005, readout_format=".3f", style={"description_width": "7px"}
    )
    assert s.readout_format == ".3f" and s.style.description_width == "7px"


def test_an_empty_range_is_refused() -> None:
    with pytest.raises(ValueError, match=r"slider 'steps': lo must be <= hi, found 3 > 1"):
        slider("steps", 2, 3, 1)
