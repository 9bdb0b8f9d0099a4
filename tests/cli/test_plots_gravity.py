"""The figures in body weights divide by the athlete's weight under the model's own gravity,
not under 9.81 m/s^2: a model on the Moon (1.62 m/s^2) draws a 1000 N force as 1000 / (m g)."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from anglesim import plots
from anglesim.model.description import load_model

MASS_KG = 80.0
MOON = 1.62  # m/s^2


@pytest.fixture
def drawn(monkeypatch):
    """The curves of every figure drawn, (x, y) per line, instead of the PNG."""
    figures = []

    def keep(fig, path):  # noqa: ANN001
        figures.append([(line.get_xdata(), line.get_ydata()) for ax in fig.axes for line in ax.lines])
        return path

    monkeypatch.setattr(plots, "_save", keep)
    return figures


def _result(variant: str = "TM") -> SimpleNamespace:
    t = np.linspace(0.0, 0.1, 11)
    grf = np.column_stack([np.full(t.size, -500.0), np.full(t.size, 1000.0)])
    return SimpleNamespace(variant=variant, time_s=t, grf_N=grf, athlete_mass_kg=MASS_KG, ball_release_time_s=0.08,
                           in_contact={"heel": np.ones(t.size, bool)})


def _recorded() -> SimpleNamespace:
    r = _result()
    return SimpleNamespace(times_s=r.time_s, grf_N=r.grf_N, name="moon_01", athlete_mass_kg=MASS_KG)


def _vertical_bw(lines) -> set[float]:  # noqa: ANN001
    return {round(float(y[0]), 6) for _, y in lines if np.size(y) and np.allclose(y, y[0]) and y[0] > 0}


def test_a_model_on_the_moon_is_drawn_in_its_own_body_weights(drawn):
    model = replace(load_model(), gravity_m_per_s2=MOON)
    simulation = SimpleNamespace(result=_result(), simulator=SimpleNamespace(model=model))
    expected = round(1000.0 / (MASS_KG * MOON), 6)
    plots.ground_reaction({"TM": simulation}, _recorded(), "grf.png")
    plots.plot_ground_reaction({"TM": _result()}, "grf.png", gravity_m_per_s2=MOON)
    plots.plot_figure4({"TM": (_result(), _recorded())}, "fig4.png", gravity_m_per_s2=MOON)
    plots.plot_trial_forces(_recorded(), {"TM": _result()}, "forces.png", gravity_m_per_s2=MOON)
    assert len(drawn) == 4
    for lines in drawn:
        assert _vertical_bw(lines) == {expected}  # 7.716 BW, not 1.274 (at 9.81)


def test_a_figure_in_body_weights_needs_a_gravity():
    with pytest.raises(TypeError, match="gravity_m_per_s2"):
        plots.plot_ground_reaction({"TM": _result()}, "grf.png")  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="gravity_m_per_s2 must be a finite number greater than 0"):
        plots.plot_figure4({"TM": (_result(), _recorded())}, "fig4.png", gravity_m_per_s2=0.0)


def test_simulations_under_two_gravities_are_not_drawn_in_one_body_weight():
    model = load_model()
    runs = {v: SimpleNamespace(result=_result(v), simulator=SimpleNamespace(model=replace(model, gravity_m_per_s2=g)))
            for v, g in (("PM", 9.81), ("TM", MOON))}
    with pytest.raises(ValueError, match="different gravities"):
        plots.ground_reaction(runs, None, "grf.png")
