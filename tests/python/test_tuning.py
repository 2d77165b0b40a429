"""Tuned SMC baselines (GASMC, PSFTC): the stored parameters beat plain SMC on their own
objective; a tiny GA/PSO run works and never loses to its starting point."""

import pytest

import halfcar_gym as hg
from halfcar_gym import tuning
from halfcar_gym.evaluate import resolve

pytest.importorskip("pymoo")


@pytest.mark.parametrize("name", ["gasmc", "psftc"])
def test_stored_baseline_beats_smc_on_its_objective(name):
    controller, params = tuning.load_baseline(name)
    assert controller == "smc"
    assert set(params) >= {"lambda", "epsilon", "gain_heave", "boundary_heave"}
    obj = tuning.objective(name)  # the tuning roads, seeds and fault
    assert obj.params_score(params) < obj.params_score({})
    assert obj.params_score({}) < obj.params_score({}, controller="passive") == pytest.approx(1.0)
    # Resolvable by name for the tables.
    nc = resolve(name)
    assert nc.controller == "smc" and dict(nc.params) == params


def test_shipped_data_file():
    from importlib import resources

    assert (resources.files("halfcar_gym") / "data" / "tuned_baselines.toml").is_file()
    with pytest.raises(ValueError, match="tuned baseline"):
        tuning.load_baseline("nope")


@pytest.mark.parametrize("name", ["gasmc", "psftc"])
def test_tiny_tuning_run(name):
    r = tuning.tune(name, pop_size=4, generations=2, seeds=[0], duration=1.0)
    assert r.objective <= r.smc_objective
    assert r.evaluated >= 8 and r.candidates_per_s > 0
    lo, hi = tuning.BOUNDS["lambda"]
    assert lo <= r.params["lambda"] <= hi
    assert r.params["gain_heave"] == r.params["gain_pitch"]
    text = tuning.write_baselines([r])
    assert f"[{name}.params]" in text
    hg.simulate("smc", duration=0.1, controller_params=r.params, record=False)


def test_objective_weights_sum_to_one():
    assert sum(tuning.WEIGHTS.values()) == pytest.approx(1.0)
    assert set(tuning.WEIGHTS) == set(hg.INDICATORS)
