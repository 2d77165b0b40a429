"""The searched gain schedule: FeatureGainSchedule (a causal state-feedback law of gain mode) and
its CMA-ES search (halfcar_gym.gain_scheduling.search)."""

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

from halfcar_gym import evaluate as ev
from halfcar_gym import scenarios
from halfcar_gym.gain_scheduling import constants as gc
from halfcar_gym.gain_scheduling import search as gs
from halfcar_gym.policies import ConstantGainPolicy, FeatureGainSchedule

ENV_ID = "halfcar_gym/HalfCarGainBench-v0"
F = len(FeatureGainSchedule.FEATURES)


def test_feature_indices_name_the_gain_env_observations():
    for schedule in ("gains", "gains_damper"):
        names = gym.make(ENV_ID, gain_schedule=schedule).unwrapped.obs_names
        assert {k: names[i] for k, i in FeatureGainSchedule._INDEX.items()} == {
            k: k for k in FeatureGainSchedule._INDEX
        }


def test_features_are_the_magnitudes_and_reaching_products():
    obs = np.zeros((1, 16))
    obs[0, [0, 1, 12, 13, 14, 15]] = [-0.2, 0.3, -1.5, 2.0, 4.0, -0.5]
    np.testing.assert_array_equal(FeatureGainSchedule.features(obs), [[1.5, 2.0, -6.0, -1.0, 0.2, 0.3]])


def test_a_bias_only_schedule_is_the_constant_policy_bit_for_bit():
    sc = replace(scenarios.load("paper-fault")[0], duration=1.0)
    const = (-0.5, 0.25, 0.5, -1.0)
    w = np.zeros((4, 1 + F))
    w[:, 0] = const
    sched = FeatureGainSchedule(w, np.ones(F))
    assert sched.env_kwargs == ConstantGainPolicy(const).env_kwargs
    kw = {"env_overrides": sched.env_kwargs, "env_id": ENV_ID}
    a = ev.run_env(sched, [(sc, [3, 4])], **kw)[0]
    b = ev.run_env(ConstantGainPolicy(const), [(sc, [3, 4])], **kw)[0]
    assert [r["cost"] for r in a] == [r["cost"] for r in b]


def test_the_feature_weights_act_and_actions_stay_in_the_band():
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(64, 16)) * 5
    w = np.zeros((2, 1 + F))
    w[0, 1] = 3.0  # heave gain rises with |s_heave|
    a, _ = FeatureGainSchedule(w, np.ones(F)).predict(obs)
    assert a.shape == (64, 2) and a.dtype == np.float32
    assert np.all(np.abs(a) <= 1.0)
    np.testing.assert_allclose(a[:, 0], np.clip(3.0 * np.abs(obs[:, 12]), -1, 1), rtol=1e-6)
    assert np.all(a[:, 1] == 0.0)
    one, _ = FeatureGainSchedule(w, np.ones(F)).predict(obs[0])
    np.testing.assert_array_equal(one, a[0])


@pytest.mark.parametrize(
    ("weights", "scales", "message"),
    [
        (np.zeros((3, 1 + F)), np.ones(F), "weights"),
        (np.zeros((2, F)), np.ones(F), "weights"),
        (np.full((2, 1 + F), np.nan), np.ones(F), "weights"),
        (np.zeros((2, 1 + F)), np.zeros(F), "scales"),
        (np.zeros((2, 1 + F)), np.ones(F - 1), "scales"),
    ],
)
def test_bad_schedule_raises_naming_the_field(weights, scales, message):
    with pytest.raises(ValueError, match=message):
        FeatureGainSchedule(weights, scales)


def test_search_reports_the_score_its_schedule_scores():
    """Rescored from scratch on the same cars, the returned policy gives the reported score."""
    sc = replace(scenarios.load("paper-fault")[0], duration=0.5)
    suites = [("paper-fault", [sc])]
    seeds = (700, 701)
    r = gs.search_schedule(
        "gains", start=(-1.0, -1.0), seeds=seeds, suites=suites, duration=None, generations=2, popsize=4
    )
    assert r.evaluations == 1 + 2 * 4 and len(r.history) == 3
    assert r.weights.shape == (2, 1 + F) and np.any(r.weights[:, 1:] != 0)
    passive = gc.passive_costs(gc.suite_jobs(suites, seeds), 0.01)
    runs = ev.run_env(r.policy(), [(sc, list(seeds))], env_overrides=gc.env_overrides("gains"), env_id=ENV_ID)
    cost = np.mean([x["cost"] for x in runs[0]])
    assert cost / np.nanmean(passive) == pytest.approx(r.score, rel=1e-12)


def test_search_refuses_a_start_of_the_wrong_length():
    with pytest.raises(ValueError, match="start"):
        gs.search_schedule("gains_damper", start=(0.0, 0.0), generations=1)
