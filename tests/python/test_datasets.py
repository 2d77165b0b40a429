"""Offline datasets: a recording loads back with Minari as it was recorded (episodes, fault labels,
the normalised score's references), and bad input is refused."""

import os

import numpy as np
import pytest

pytest.importorskip("minari")
pytest.importorskip("h5py")

import minari  # noqa: E402

from halfcar_gym import cli, datasets  # noqa: E402


@pytest.fixture
def minari_path(tmp_path, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    return tmp_path / "minari"


def test_a_recording_round_trips(minari_path):
    ds = datasets.record("lqr", episodes=3, out=minari_path, faults="random", seed=7)
    back = minari.load_dataset(ds.spec.dataset_id)
    assert back.spec.dataset_id == "halfcar/random-faults/lqr-v0"
    assert back.total_episodes == 3 and back.total_steps == 1500
    episodes = list(back.iterate_episodes())
    for i, ep in enumerate(episodes):
        assert ep.observations.shape == (501, back.observation_space.shape[0])
        assert ep.actions.shape == (500, 2) and np.isfinite(ep.actions).all()
        assert ep.truncations[-1] and not ep.truncations[:-1].any() and not ep.terminations.any()
        assert set(datasets.INFO_KEYS) <= set(ep.infos)
        assert ep.infos["fault_kind"].shape == (501, 2)
        np.testing.assert_allclose(ep.infos["t"][:, 0] if ep.infos["t"].ndim > 1 else ep.infos["t"],
                                   np.arange(501) * 0.01, atol=1e-9)  # fmt: skip
        # Random faults at full severity: every car has one (failure probability 1).
        assert (ep.infos["fault_kind"][-1] != 0).any(), i
    meta = back.storage.metadata
    # The normalisers are passive's and lqr's returns on the same cars: lqr's own recording
    # scores exactly 1.
    returns = np.array([ep.rewards.sum() for ep in episodes])
    assert meta["ref_max_score"] == pytest.approx(returns.mean(), rel=1e-12)
    assert meta["ref_min_score"] < meta["ref_max_score"]
    assert float(np.mean(minari.get_normalized_score(back, returns))) == pytest.approx(1.0)


def test_the_score_is_zero_for_passive_and_one_for_the_reference(minari_path):
    passive = datasets.record("passive", episodes=2, out=minari_path, reference="lqr")
    returns = np.array([ep.rewards.sum() for ep in passive.iterate_episodes()])
    assert float(np.mean(minari.get_normalized_score(passive, returns))) == pytest.approx(0.0, abs=1e-12)


def test_an_agent_records_in_its_own_env(minari_path):
    ds = datasets.record("ppo-force-road-linear-healthy", episodes=2, out=minari_path)
    ep = next(ds.iterate_episodes())
    # Its observation: the state (privileged) with 32 road-history points.
    assert ep.observations.shape[1] == 47 and ds.total_steps == 1000


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"episodes": 0}, "episodes"),
        ({"episodes": 2.5}, "episodes"),
        ({"faults": "some"}, "faults"),
        ({"seed": -1}, "seed"),
        ({"reference": "best"}, "reference"),
    ],
)
def test_bad_input_names_the_field(minari_path, kw, field):
    args = {"episodes": 1, **kw}
    with pytest.raises(ValueError, match=field):
        datasets.record("lqr", out=minari_path, **args)


def test_the_cli_writes_a_loadable_dataset(minari_path, capsys):
    out = minari_path.parent / "cli-datasets"
    args = ["dataset", "--policy", "lqr", "--episodes", "2", "--observe", "state", "--road-history", "32"]
    rc = cli.main([*args, "--out", str(out)])
    assert rc == 0
    assert "halfcar/healthy/lqr-v0" in capsys.readouterr().out
    os.environ["MINARI_DATASETS_PATH"] = str(out)
    assert minari.load_dataset("halfcar/healthy/lqr-v0").total_episodes == 2
    assert cli.main(["dataset", "--policy", "lqr", "--episodes", "0", "--out", str(out)]) == 2
    assert "episodes = 0" in capsys.readouterr().err
