"""simulate(): its result contract, analytic statics, determinism, sanity figures."""

import numpy as np
import pytest
from scipy.optimize import brentq

import halfcar_gym as hg

SERIES_KEYS = {"t", *hg.INDICATORS, "force_front", "force_rear", "command_front", "command_rear",
               "road_front", "road_rear", "state"}  # fmt: skip


def test_result_has_the_six_metrics_and_series():
    r = hg.simulate("passive", duration=1.0)
    assert set(r.metrics) == set(hg.INDICATORS)
    assert set(r.series) == SERIES_KEYS
    assert r.series["t"].shape == (1000,)
    assert r.series["state"].shape == (1000, 8)
    assert r.series["t"][-1] == pytest.approx(1.0)
    for key in hg.INDICATORS:
        direct = np.sqrt(np.mean(r.series[key] ** 2))
        assert r.metrics[key] == pytest.approx(direct, rel=1e-9), key
    assert r.diverged_at is None


def test_constant_force_settles_at_the_cubic_spring_deflection(params):
    """On a flat road a constant actuator force u balances the spring: ks d + ksn d³ = u, wheels at 0."""
    u = 1500.0
    r = hg.simulate(lambda state: (u, u), duration=8.0, road=hg.Road.flat())
    d_expected = brentq(lambda d: params["ks_front"] * d + params["ksn_front"] * d**3 - u, 0, 1)
    assert d_expected < u / params["ks_front"]  # the cubic term stiffens
    assert r.series["defl_front"][-1] == pytest.approx(d_expected, rel=1e-4)
    assert r.series["defl_rear"][-1] == pytest.approx(d_expected, rel=1e-4)
    assert r.series["state"][-1, 2] == pytest.approx(0.0, abs=1e-7)
    assert r.series["tire_load_front"][-1] == pytest.approx(0.0, abs=0.05)


def test_same_seed_same_run_different_seed_different_run():
    a = hg.simulate("passive", duration=2.0, seed=3)
    b = hg.simulate("passive", duration=2.0, seed=3)
    c = hg.simulate("passive", duration=2.0, seed=4)
    np.testing.assert_array_equal(a.series["state"], b.series["state"])
    assert a.metrics != c.metrics


def test_callable_controller_called_every_control_period():
    calls = []

    def controller(state):
        calls.append(state.copy())
        return (100.0, -100.0)

    r = hg.simulate(controller, duration=0.5, control_period=0.01, road=hg.Road.flat())
    assert len(calls) == 50
    assert calls[0].shape == (8,)
    np.testing.assert_allclose(r.series["command_front"], 100.0)
    np.testing.assert_allclose(r.series["force_rear"], -100.0)


def test_force_saturates_at_the_limit():
    r = hg.simulate(lambda s: (1e5, -1e5), duration=0.1, road=hg.Road.flat(), params={"force_limit": 2000.0})
    np.testing.assert_allclose(r.series["force_front"], 2000.0)
    np.testing.assert_allclose(r.series["force_rear"], -2000.0)
    assert r.extra["peak_force_front"] == pytest.approx(2000.0)


def test_passive_class_b_matches_paper_notes_sanity_figures():
    """paper-notes quotes ~0.9 m/s², 0.37 rad/s², 9/5.5 mm, 1.2 kN with the literature's two-sided
    gain; our ISO-exact one-sided road is exactly √2 smoother (linear system, same noise)."""
    sanity = {"body_acc": 0.9, "pitch_acc": 0.37, "defl_front": 0.009, "defl_rear": 0.0055,
              "tire_load_front": 1200.0, "tire_load_rear": 1200.0}  # fmt: skip
    road = hg.Road.iso8608("B", 60 / 3.6, two_sided=True)
    runs = [hg.simulate("passive", duration=20.0, road=road, seed=s, record=False).metrics for s in range(4)]
    for key, expected in sanity.items():
        mean = np.mean([m[key] for m in runs])
        assert mean == pytest.approx(expected, rel=0.2), key
    one_sided = hg.simulate("passive", duration=20.0, seed=0, record=False).metrics
    ratio = runs[0]["body_acc"] / one_sided["body_acc"]
    assert ratio == pytest.approx(np.sqrt(2), rel=0.02)


def _envelope(amplitude: float, zeta: float, omega: float, t: float) -> float:
    """Envelope of a released underdamped oscillator, x0 e^(-ζωt)/√(1-ζ²)."""
    return amplitude * np.exp(-zeta * omega * t) / np.sqrt(1 - zeta**2)


def test_free_decay_follows_the_linear_modes_damping():
    """From an initial heave and pitch, the envelope decays as exp(-ζ ωn t) of the linear modes."""
    x0 = [0.03, 0.01, 0, 0, 0, 0, 0, 0]
    r = hg.simulate("passive", duration=4.0, road=hg.Road.flat(), initial_state=x0)
    t, state = r.series["t"], r.series["state"]
    modes = {m["name"]: m for m in hg.modes()}
    for column, name, amplitude in [(0, "heave", 0.03), (1, "pitch", 0.01)]:
        m = modes[name]
        omega, zeta = 2 * np.pi * m["natural_hz"], m["damping_ratio"]
        period = 1.0 / (m["natural_hz"] * np.sqrt(1 - zeta**2))
        for t_end in (2.0, 4.0):
            window = (t > t_end - period) & (t <= t_end)
            peak = np.abs(state[window, column]).max()
            # The window's peak lies between the envelope at its end and at its start.
            low = _envelope(amplitude, zeta, omega, t_end)
            high = _envelope(amplitude, zeta, omega, t_end - period)
            assert 0.9 * low < peak < 1.05 * high, (name, t_end, peak)


def test_literal_damper_law_is_an_option(params):
    x0 = [0.03, 0.0, 0, 0, 0, 0, 0, 0]
    signed = hg.simulate("passive", duration=1.0, road=hg.Road.flat(), initial_state=x0)
    literal = hg.simulate("passive", duration=1.0, road=hg.Road.flat(), initial_state=x0,
                          params={"damper_law": "literal"})  # fmt: skip
    assert not np.allclose(signed.series["state"], literal.series["state"])


def test_linearize_and_modes_agree():
    lin = hg.linearize()
    assert lin["A"].shape == (8, 8) and lin["B"].shape == (8, 2) and lin["E"].shape == (8, 4)
    eig = np.linalg.eigvals(lin["A"])
    natural = sorted(np.abs(eig[eig.imag > 0]) / (2 * np.pi))
    modes = hg.modes()
    assert [m["name"] for m in modes] == ["pitch", "heave", "wheel_hop_front", "wheel_hop_rear"]
    np.testing.assert_allclose(natural, sorted(m["natural_hz"] for m in modes), rtol=1e-9)
    assert modes[1]["undamped_hz"] == pytest.approx(1.34, abs=0.06)
    assert modes[0]["undamped_hz"] == pytest.approx(0.96, abs=0.05)
    assert modes[2]["undamped_hz"] == pytest.approx(15.3, abs=0.5)


def test_wk_weighting_matches_iso_2631_values():
    assert hg.wk_gain(1.0) == pytest.approx(0.482, rel=0.01)
    assert hg.wk_gain(6.3) == pytest.approx(1.054, rel=0.01)
    assert hg.wk_gain(20.0) == pytest.approx(0.636, rel=0.01)
