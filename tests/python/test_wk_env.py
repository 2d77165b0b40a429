"""ISO 2631-1 Wk-weighted body acceleration in env runs: the native WkFilterBank weights a sine by
the analytic Wk gain, and the benchmark's Wk RMS (body acceleration sampled once per control
period) agrees with simulate's plant-rate value within the tolerance scripts/results/wk_control_rate.py
measured."""

import math

import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym import benchmark
from halfcar_gym._registration import BENCHMARK_KWARGS

pytest.importorskip("matplotlib")


def iso_wk(f_hz: float) -> float:
    """|Wk(j 2π f)| of ISO 2631-1 (Annex A): band limit (0.4 Hz high-pass, 100 Hz low-pass,
    Butterworth), acceleration-velocity transition (12.5 Hz, Q 0.63) and upward step
    (2.37 Hz / 3.35 Hz, Q 0.91), from the analog transfer functions."""
    s = 2j * math.pi * f_hz
    w = [2 * math.pi * f for f in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35)]
    q1, q4, q5, q6 = 1 / math.sqrt(2), 0.63, 0.91, 0.91
    hh = s**2 / (s**2 + w[0] / q1 * s + w[0] ** 2)
    hl = w[1] ** 2 / (s**2 + w[1] / q1 * s + w[1] ** 2)
    ht = (1 + s / w[2]) / (1 + s / (q4 * w[3]) + (s / w[3]) ** 2)
    hs = (s**2 + w[4] / q5 * s + w[4] ** 2) / (s**2 + w[5] / q6 * s + w[5] ** 2)
    return abs(hh * hl * ht * hs)


@pytest.mark.parametrize("dt", [1e-3, 2e-3, 1e-2])
def test_bank_weights_a_6_hz_sine_by_the_wk_gain(dt):
    f, amp = 6.0, np.array([1.0, 2.5, 0.0])
    bank = hg.WkFilterBank(3, dt)
    out = np.zeros(3)
    settle, window = round(20.0 / dt), round(10.0 / dt)  # 10 s = 60 whole periods
    acc = np.zeros(3)
    for k in range(settle + window):
        bank.step(amp * math.sin(2 * math.pi * f * k * dt), out=out)
        if k >= settle:
            acc += out**2
    gain = np.sqrt(acc / window) / (np.maximum(amp, 1e-300) / math.sqrt(2))
    # ISO 2631-1 Table 3: 0.482 at 1 Hz, 1.054 at 6.3 Hz, 0.636 at 20 Hz.
    assert [round(iso_wk(x), 3) for x in (1.0, 6.3, 20.0)] == pytest.approx([0.482, 1.054, 0.636], abs=8e-3)
    assert gain[0] == pytest.approx(iso_wk(f), rel=2e-3)
    assert gain[1] == pytest.approx(iso_wk(f), rel=2e-3)  # linear: the same for any amplitude
    assert gain[0] == pytest.approx(bank.gain(f), rel=1e-3)
    assert out[2] == 0.0 and bank.samples().tolist() == [settle + window] * 3
    # The whole-run RMS includes the start-up transient, so it is close to but not the gain.
    assert bank.rms()[0] / (1 / math.sqrt(2)) == pytest.approx(iso_wk(f), rel=2e-2)


def test_bank_mask_reset_and_validation():
    bank = hg.WkFilterBank(2, 0.01)
    assert math.isnan(bank.rms()[0])
    bank.step(np.array([1.0, 1.0]), live=np.array([True, False]))
    assert bank.samples().tolist() == [1, 0]
    bank.reset(np.array([True, False]))
    assert bank.samples().tolist() == [0, 0]
    with pytest.raises(ValueError, match="length 2"):
        bank.step(np.zeros(3))
    with pytest.raises(ValueError, match="dt"):
        hg.WkFilterBank(2, 0.0)
    # 10 ms sampling: the 100 Hz band limit is beyond Nyquist and left out, the rest holds.
    assert hg.wk_gain(1.0, 0.01) == pytest.approx(0.482, rel=1e-2)


#: |benchmark Wk RMS / simulate's - 1| measured by scripts/results/wk_control_rate.py (paper-healthy, 10 s,
#: seeds 0-4), rounded up: at 10 ms passive 1.23 %, lqr 11.7 %; at 2 ms passive 0.03 %, lqr 1.48 %.
TOLERANCE = {("passive", 0.01): 0.015, ("lqr", 0.01): 0.125, ("passive", 0.002): 0.002, ("lqr", 0.002): 0.02}


def test_benchmark_wk_agrees_with_simulate():
    seeds = [0, 1]
    result = benchmark.run(
        ["paper-healthy"],
        periods=[0.01, 0.002],
        seeds=seeds,
        policies=["passive", "lqr"],
        agents=None,
        series=False,
        progress=False,
    )
    sc = result.suites[0].scenarios[0]
    assert sc.duration == 10.0
    weights = {f"lqr_weight_{k}": v for k, v in BENCHMARK_KWARGS["reward_weights"].items()}
    errors = {}
    for (policy, period), tol in TOLERANCE.items():
        for r in (r for r in result.runs if r["policy"] == policy and r["period"] == period):
            sim = hg.simulate(
                policy,
                duration=sc.duration,
                dt=sc.dt,
                road=sc.road,
                fault=sc.fault,
                seed=r["seed"],
                control_period=period,
                record=False,
                controller_params=weights if policy == "lqr" else None,
            )
            # The same run: the plant-rate body acceleration RMS agrees to round-off.
            assert r["body_acc"] == pytest.approx(sim.metrics["body_acc"], rel=1e-6)
            err = r["body_acc_wk"] / sim.extra["body_acc_wk"] - 1.0
            errors[(policy, period, r["seed"])] = err
            assert abs(err) < tol, (policy, period, r["seed"], err)
    assert len(errors) == 4 * len(seeds)
    # The error is the control-rate sampling's: small at 2 ms, largest for lqr at 10 ms.
    assert max(abs(errors[("lqr", 0.01, s)]) for s in seeds) > max(
        abs(errors[("lqr", 0.002, s)]) for s in seeds
    )
    table = result.markdown(0.01, "paper-healthy")
    wk_col = table.splitlines()[0].split(" | ").index("Wk body_acc (m/s²)")
    for line in table.splitlines()[2:]:
        assert line.split(" | ")[wk_col] != "–", line
    notes = "\n".join(result._notes())
    assert "sampled once per control period" in notes and "'–'" not in notes
