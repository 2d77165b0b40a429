"""FaultSampler and DomainRandomisation from Python: settings, validation, distributions."""

import numpy as np
import pytest
from scipy import stats

import halfcar_gym as hg

N = 10_000
ALPHA = 1e-3


def test_defaults_and_dict_round_trip():
    fs = hg.FaultSampler()
    assert fs.severity == 1.0
    assert fs.kinds == ["gain", "bias", "stuck", "dead", "intermittent", "drift"]
    again = hg.FaultSampler(**fs.to_dict())
    assert again == fs
    assert again.draw(5, 3) == fs.draw(5, 3)
    assert hg.FAULT_KIND_NAMES == ["none", "gain", "bias", "stuck", "dead", "intermittent", "drift"]


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"severity": 1.5}, "severity"),
        ({"severity": -0.1}, "severity"),
        ({"severity": float("nan")}, "severity"),
        ({"kinds": []}, "kinds"),
        ({"kinds": ["gain", "melted"]}, "kinds"),
        ({"kinds": "gain"}, "kinds"),
        ({"kinds": ["dead", "dead"]}, "kinds"),
        ({"failure_probability": 2.0}, "failure_probability"),
        ({"onset_s": (5.0, 1.0)}, "onset_s"),
        ({"onset_s": (1.0,)}, "onset_s"),
        ({"intermittent_duty": (0.0, 0.5)}, "intermittent_duty"),
        ({"drift_rate_per_s": (0.5, 0.1)}, "drift_rate_per_s"),
        ({"gain_min": -1.0}, "gain_min"),
        ({"bias_max_n": float("inf")}, "bias_max_n"),
    ],
)
def test_bad_settings_raise_value_error_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        hg.FaultSampler(**kwargs)
    fs = hg.FaultSampler()
    name, value = next(iter(kwargs.items()))
    before = fs.to_dict()
    with pytest.raises(ValueError, match=field):
        setattr(fs, name, value)
    assert fs.to_dict() == before, "a refused setting leaves the sampler unchanged"


def test_setters_change_the_draws_between_calls():
    fs = hg.FaultSampler(severity=0.0, failure_probability=1.0)
    assert all(fs.draw(s) == hg.Fault.none() for s in range(2000))
    fs.severity = 1.0
    kinds = {fs.draw(s).front["kind"] for s in range(200)}
    assert kinds == {"gain", "bias", "stuck", "dead", "intermittent", "drift"}
    fs.kinds = ["drift"]
    f = fs.draw(1)
    assert f.front["kind"] == f.rear["kind"] == "drift"
    assert 0.02 <= f.front["rate_per_s"] <= 0.2 and 0.2 <= f.front["floor"] <= 1.0


def test_draw_depends_only_on_seed_and_episode():
    fs = hg.FaultSampler()
    assert fs.draw(7, 4) == fs.draw(7, 4)
    assert fs.copy().draw(7, 4) == fs.draw(7, 4)
    assert len({repr(fs.draw(7, e)) for e in range(50)}) > 30  # ~1/4 are healthy
    # The numpy-Generator protocol of Python samplers: same generator state, same fault.
    a = fs.sample(np.random.default_rng(3))
    b = fs.sample(np.random.default_rng(3))
    assert a == b


def test_kind_and_failure_distributions_chi_square():
    fs = hg.FaultSampler(severity=0.8, failure_probability=0.75)
    q = 0.8 * 0.75
    names = ["none", *fs.kinds]
    counts = dict.fromkeys(names, 0)
    both = np.zeros(4, dtype=int)
    for s in range(N):
        f = fs.draw(s + 10**6, episode=2)
        counts[f.front["kind"]] += 1
        counts[f.rear["kind"]] += 1
        both[int(f.front["kind"] != "none") + 2 * int(f.rear["kind"] != "none")] += 1
    observed = np.array([counts[k] for k in names])
    expected = 2 * N * np.array([1 - q] + [q / 6] * 6)
    chi = stats.chisquare(observed, expected)
    print(f"chi2 kinds incl. healthy: {observed.tolist()} X2={chi.statistic:.2f} p={chi.pvalue:.3f}")
    assert chi.pvalue > ALPHA
    pair = stats.chisquare(both, N * np.array([(1 - q) ** 2, q * (1 - q), (1 - q) * q, q * q]))
    print(f"chi2 failing actuators: {both.tolist()} X2={pair.statistic:.2f} p={pair.pvalue:.3f}")
    assert pair.pvalue > ALPHA


def test_magnitudes_and_onsets_ks():
    s = 0.6
    fs = hg.FaultSampler(
        severity=s, kinds=["gain"], failure_probability=1.0, gain_min=0.1, onset_s=(1.0, 4.0)
    )
    deltas, onsets = [], []
    for seed in range(N):
        f = fs.draw(seed)
        for a in (f.front, f.rear):
            if a["kind"] == "gain":  # fails with probability s · 1
                deltas.append(a["effectiveness"])
                onsets.append(a["onset"])
    assert abs(len(deltas) / (2 * N) - s) < 0.02
    lo = 1 - s * (1 - 0.1)
    ks = stats.kstest(deltas, stats.uniform(loc=lo, scale=1 - lo).cdf)
    print(f"KS gain: D={ks.statistic:.4f} p={ks.pvalue:.3f}")
    assert ks.pvalue > ALPHA
    ks = stats.kstest(onsets, stats.uniform(loc=1.0, scale=3.0).cdf)
    print(f"KS onset: D={ks.statistic:.4f} p={ks.pvalue:.3f}")
    assert ks.pvalue > ALPHA
    # The test can fail: the wrong range is rejected.
    assert stats.kstest(deltas, stats.uniform(loc=lo - 0.05, scale=1.05 - lo).cdf).pvalue < ALPHA


def test_drift_fault_from_python():
    f = hg.Fault.drift(front=True, rear=False, rate_per_s=0.1, floor=0.5, onset=1.0)
    assert f.front == {"kind": "drift", "rate_per_s": 0.1, "floor": 0.5, "onset": 1.0}
    assert f.rear["kind"] == "none"
    assert f.effectiveness(0.5) == (1.0, 1.0)
    assert f.effectiveness(3.0) == pytest.approx((0.8, 1.0))
    assert f.effectiveness(100.0) == pytest.approx((0.5, 1.0))
    with pytest.raises(ValueError, match="floor"):
        hg.Fault.drift(floor=1.5)
    with pytest.raises(ValueError, match="rate_per_s"):
        hg.Fault.drift(rate_per_s=-0.1)


def test_fault_sampler_works_as_python_sampler_of_the_env():
    import gymnasium as gym

    env = gym.make("halfcar_gym/HalfCar-v0", faults=hg.FaultSampler(severity=1.0, failure_probability=1.0))
    _, info = env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    env.close()


def test_domain_randomisation():
    dr = hg.DomainRandomisation(
        road_classes=["C"], speed_mps=(20.0, 25.0), mass=0.2, force_limit_n=(1000, 2000)
    )
    p, road = dr.draw(3, episode=1)
    base = hg.default_params()
    assert 0.8 * base["body_mass"] <= p["body_mass"] <= 1.2 * base["body_mass"]
    assert p["ks_front"] == base["ks_front"]
    assert 1000 <= p["force_limit"] <= 2000
    assert 20.0 <= road.speed_mps <= 25.0
    assert dr.draw(3, episode=1) == (p, road) or repr(dr.draw(3, 1)[1]) == repr(road)
    masses = [dr.draw(s)[0]["body_mass"] / base["body_mass"] for s in range(3000)]
    ks = stats.kstest(masses, stats.uniform(loc=0.8, scale=0.4).cdf)
    assert ks.pvalue > ALPHA
    keep = hg.DomainRandomisation(road_classes=None)
    flat = hg.Road.flat(12.0)
    assert repr(keep.draw(1, road=flat)[1]) == repr(flat)
    dr.mass = 0.5
    assert dr.mass == 0.5
    for kwargs, field in [
        ({"road_classes": []}, "road_classes"),
        ({"road_classes": ["Q"]}, "road_class"),
        ({"speed_mps": (30.0, 10.0)}, "speed_mps"),
        ({"mass": 1.0}, "mass"),
        ({"damping": -0.2}, "damping"),
        ({"force_limit_n": (0.0, 10.0)}, "force_limit_n"),
    ]:
        with pytest.raises(ValueError, match=field):
            hg.DomainRandomisation(**kwargs)
    with pytest.raises(ValueError, match="stiffness"):
        dr.stiffness = 3.0


def test_samplers_pickle_and_copy():
    import copy
    import pickle

    fs = hg.FaultSampler(severity=0.3, kinds=["drift", "stuck"], onset_s=(1.0, 2.0))
    for other in (pickle.loads(pickle.dumps(fs)), copy.deepcopy(fs), copy.copy(fs)):
        assert other == fs and other is not fs and other.draw(4, 2) == fs.draw(4, 2)
    dr = hg.DomainRandomisation(road_classes=["D"], mass=0.1, force_limit_n=(500.0, 900.0))
    back = pickle.loads(pickle.dumps(dr))
    assert back == dr and hg.DomainRandomisation(**dr.to_dict()) == dr
    assert repr(back.draw(3)) == repr(dr.draw(3))
