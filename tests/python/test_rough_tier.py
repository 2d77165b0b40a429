"""The rough-road tier: its suite, its training env and its per-road tables in the benchmark."""

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym import _registration, scenarios, training
from halfcar_gym.benchmark import run
from halfcar_gym.benchmark.suites import DEFAULT_SUITES, fault_kind, quick_scenarios, road_of


def test_the_suite_is_healthy_roads_and_random_faults_on_two_roads():
    suite = scenarios.load("rough-roads")
    assert "rough-roads" in scenarios.list() and "rough-roads" in DEFAULT_SUITES
    healthy = [sc for sc in suite if fault_kind(sc) == "none"]
    assert [road_of(sc) for sc in healthy] == [f"{c} {v} km/h" for c in "CDE" for v in (40, 70, 100, 120)]
    for sc in healthy:
        cls, kmh = sc.name.split("-")
        assert sc.road.speed_mps == pytest.approx(float(kmh.removesuffix("kmh")) / 3.6)
    faulty = [sc for sc in suite if fault_kind(sc) != "none"]
    kinds = ["gain", "bias", "stuck", "dead", "intermittent", "drift"]
    assert [fault_kind(sc) for sc in faulty] == kinds * 2
    assert {road_of(sc) for sc in faulty[:6]} == {"D 100 km/h"} and {road_of(sc) for sc in faulty[6:]} == {
        "E 100 km/h"
    }
    quick = quick_scenarios(list(suite))
    assert [sc.name for sc in quick][:3] == ["C-100kmh", "D-100kmh", "E-100kmh"]
    assert sorted(fault_kind(sc) for sc in quick[3:]) == sorted(kinds)


def _suite_file(tmp_path, generate: str):
    path = tmp_path / "two-roads.toml"
    path.write_text(
        'suite = "two-roads"\nversion = 1\ndescription = "x"\nduration = 1.0\nseeds = [0]\n\n'
        f"[generate]\ncount = 4\ndraw_seed = 1\n{generate}\n"
        '[generate.fault_sampler]\nkinds = ["gain", "bias"]\nfailure_probability = 1.0\n'
    )
    return path


def test_generated_faults_cycle_over_the_roads(tmp_path):
    path = _suite_file(
        tmp_path,
        'name = "{road}-{index}-{kind}"\nroads = [{ kind = "iso8608", class = "C", speed_kmh = 50.0 }, '
        '{ kind = "flat", speed_kmh = 30.0 }]',
    )
    suite = scenarios.load(path)
    assert [sc.name for sc in suite] == ["C-50kmh-0-gain", "C-50kmh-1-bias", "road1-2-gain", "road1-3-bias"]
    assert [round(sc.road.speed_mps * 3.6) for sc in suite] == [50, 50, 30, 30]


@pytest.mark.parametrize(
    "generate, match",
    [
        ('road = { kind = "flat" }\nroads = [{ kind = "flat" }]', "generate.roads"),
        ("roads = []", "generate.roads"),
        ('roads = [{ kind = "iso8608", class = "Z", speed_kmh = 50.0 }]', r"generate.roads\[0\]"),
    ],
)
def test_bad_roads_name_the_field(tmp_path, generate, match):
    with pytest.raises(ValueError, match=match):
        scenarios.load(_suite_file(tmp_path, generate))


def test_the_training_env_draws_class_and_speed_per_episode():
    assert training.env_id_for("force", "rough") == _registration.ROUGH_ENV_ID
    with pytest.raises(ValueError, match="roads"):
        training.env_id_for("gain", "rough")
    with pytest.raises(ValueError, match="roads"):
        training.env_id_for("force", "bumpy")
    env = gym.make_vec(_registration.ROUGH_ENV_ID, num_envs=64, vectorization_mode="vector_entry_point")
    env.reset(seed=list(range(64)))
    core = env.unwrapped._engine.core
    speeds = np.array([core.plant_view(i)["speed_mps"] * 3.6 for i in range(64)])
    assert speeds.min() >= 40.0 and speeds.max() <= 120.0 and speeds.std() > 15.0


def test_a_rough_run_saves_and_restores_its_roads():
    kw = {"randomisation": _registration.rough_road_sampler(), "faults": None}
    back = training.env_kwargs_from_json(training.env_kwargs_to_json(kw))
    assert isinstance(back["randomisation"], hg.DomainRandomisation)
    assert back["randomisation"].to_dict() == kw["randomisation"].to_dict()


def test_the_quick_benchmark_has_a_table_per_road():
    result = run(
        ["rough-roads"], periods=[0.01], seeds=[0], duration=0.3, quick=True, policies=["passive", "lqr"],
        agents=None, series=False, progress=False,
    )  # fmt: skip
    table = result.roads_markdown(0.01, "rough-roads")
    head, _, *rows = table.strip().splitlines()
    assert head == "| policy | mode | C 100 km/h | D 100 km/h | E 100 km/h | score (these roads) |"
    assert [r.split(" | ")[0] for r in rows] == ["| passive", "| lqr"]
    *lqr, lqr_score = rows[1].strip("| ").split(" | ")[2:]
    assert all(0.5 < float(c.split(" ± ")[0]) < 1.0 for c in lqr)
    # without nmpc in the run, lqr is the healthy roads' reference: 100 by definition; passive 0
    assert lqr_score == "100.0 ± 0.0" and rows[0].strip("| ").split(" | ")[-1] == "0.0 ± 0.0"
    assert "Healthy cost / passive by road (rough-roads" in result.summary()
