"""halfcar_gym.fdi.scoring: hand-made detector outputs with known scores."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from halfcar_gym.fdi import KIND_NAMES, FdiConfig, confusion_labels, score, stack_infos

DT = 0.01
P = 3  # default persistence


def code(kind: str) -> int:
    return KIND_NAMES.index(kind)


def make_truth(
    n: int = 300,
    kinds: tuple[str, str] = ("bias", "none"),
    onset_steps: tuple[int, int] = (100, 0),
    gain: float = 0.6,
    bias_n: float = 300.0,
    stuck_n: float = -150.0,
) -> dict[str, np.ndarray]:
    """One car's truth; a fault's onset is the time of step ``onset_steps[a]`` (exactly)."""
    t = DT * np.arange(1, n + 1)
    kind = np.array([code(k) for k in kinds], dtype=np.int64)
    onset = np.array([t[s] if k != "none" else 0.0 for k, s in zip(kinds, onset_steps, strict=True)])
    active = (kind != 0)[None, :] & (t[:, None] >= onset[None, :])
    eff = np.ones((n, 2))
    bias = np.zeros((n, 2))
    stuck = np.zeros((n, 2))
    for a, k in enumerate(kinds):
        on = active[:, a]
        if k == "gain":
            eff[on, a] = gain
        elif k in ("dead", "stuck"):
            eff[on, a] = 0.0
        elif k == "intermittent":
            eff[on, a] = np.where((np.arange(n)[on] // 50) % 2 == 0, 0.3, 1.0)
        elif k == "drift":
            eff[on, a] = np.maximum(0.2, 1.0 - 0.1 * (t[on] - onset[a]))
        if k == "bias":
            bias[on, a] = bias_n
        if k == "stuck":
            stuck[on, a] = stuck_n
    return {
        "t": t,
        "fault_kind": kind,
        "fault_onset": onset,
        "fault_active": active,
        "fault_effectiveness": eff,
        "fault_bias_n": bias,
        "fault_stuck_force_n": stuck,
    }


def perfect(truth: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Alarm exactly from the onset, the right kind, exact estimates."""
    active = truth["fault_active"]
    return {
        "alarm": active.copy(),
        "kind": np.where(active, truth["fault_kind"][None, :], 0),
        "effectiveness": truth["fault_effectiveness"].copy(),
        "bias_n": truth["fault_bias_n"] + truth["fault_stuck_force_n"],
    }


def silent(n: int) -> dict[str, np.ndarray]:
    """A detector that never alarms."""
    return {
        "alarm": np.zeros((n, 2), dtype=bool),
        "kind": np.zeros((n, 2), dtype=np.int64),
        "effectiveness": np.ones((n, 2)),
        "bias_n": np.zeros((n, 2)),
    }


def alarm_from(
    out: dict[str, np.ndarray], actuator: int, step: int, kind: str, stop: int | None = None
) -> None:
    out["alarm"][step:stop, actuator] = True
    out["kind"][step:stop, actuator] = code(kind)


def cell(s, true: str, pred: str) -> int:
    labels = list(s.confusion_labels)
    return int(s.confusion_matrix[labels.index(true), labels.index(pred)])


def test_kind_names_match_extension() -> None:
    try:
        import halfcar_gym._core as core
    except ImportError:  # pragma: no cover - extension not built
        pytest.skip("halfcar_gym._core does not import")
    assert tuple(core.FAULT_KIND_NAMES) == KIND_NAMES


def test_perfect_detector() -> None:
    truth = make_truth(kinds=("bias", "none"))
    s = score([(truth, perfect(truth))])
    b = s.kinds["bias"]
    assert b.events == 1
    assert b.detection_delay_median_s == pytest.approx((P - 1) * DT)
    assert b.detection_delay_p95_s == pytest.approx((P - 1) * DT)
    assert b.missed_detection_rate == 0.0
    assert b.isolation_accuracy == 1.0
    assert b.effectiveness_rmse == 0.0 and b.bias_rmse_n == 0.0
    assert s.healthy.false_alarms == 0
    assert s.healthy.car_hours == pytest.approx(1.01 / 3600)  # healthy until the onset, t[100] = 1.01 s
    assert s.healthy.false_alarms_per_hour == 0.0
    (ev,) = s.events
    assert (ev.kind, ev.actuator, ev.detected, ev.missed, ev.censored) == ("bias", 0, True, False, False)
    assert ev.predicted == "bias@front" and ev.isolated and ev.label == "bias@front"
    assert (ev.size, ev.size_unit) == (300.0, "N")
    assert cell(s, "bias@front", "bias@front") == 1 and s.confusion_matrix.sum() == 1
    # kinds without events: no data, never NaN
    assert s.kinds["gain"].events == 0 and s.kinds["gain"].detection_delay_median_s is None
    assert s.kinds["gain"].missed_detection_rate is None and s.kinds["gain"].effectiveness_rmse is None


@pytest.mark.parametrize("kind", KIND_NAMES[1:])
def test_perfect_detector_every_kind(kind: str) -> None:
    truth = make_truth(n=600, kinds=("none", kind), onset_steps=(0, 150))
    s = score([(truth, perfect(truth))])
    k = s.kinds[kind]
    assert (k.events, k.missed_detection_rate, k.isolation_accuracy) == (1, 0.0, 1.0)
    assert k.detection_delay_median_s == pytest.approx((P - 1) * DT)
    assert k.effectiveness_rmse == 0.0 and k.bias_rmse_n == 0.0
    size = {"gain": 0.4, "bias": 300.0, "stuck": 150.0, "dead": 1.0, "intermittent": 0.7, "drift": 0.449}[
        kind
    ]
    assert s.events[0].size == pytest.approx(size)
    assert s.events[0].actuator == 1


def test_never_alarms() -> None:
    truth = make_truth(kinds=("stuck", "none"))
    s = score([(truth, silent(300))])
    k = s.kinds["stuck"]
    assert k.missed_detection_rate == 1.0 and k.isolation_accuracy == 0.0
    assert k.detection_delay_median_s is None and k.detection_delay_p95_s is None
    (ev,) = s.events
    assert not ev.detected and ev.missed and ev.delay_s is None and ev.predicted == "none@front"
    assert cell(s, "stuck@front", "none@front") == 1


def test_late_by_0_2_s_within_deadline() -> None:
    truth = make_truth(kinds=("bias", "none"), onset_steps=(100, 0))
    out = silent(300)
    alarm_from(out, 0, 100 + 20, "bias")  # 0.2 s late
    s = score([(truth, out)], FdiConfig(deadline_s={"bias": 0.5}))
    (ev,) = s.events
    assert ev.detected and not ev.missed
    assert ev.delay_s == pytest.approx(0.2 + (P - 1) * DT)
    assert s.kinds["bias"].missed_detection_rate == 0.0


def test_deadline_miss_is_detected_late() -> None:
    truth = make_truth(kinds=("gain", "none"), onset_steps=(100, 0))
    out = silent(300)
    alarm_from(out, 0, 100 + 150, "gain")  # persistence met 1.52 s after the onset; deadline 1.0 s
    s = score([(truth, out)])
    (ev,) = s.events
    assert ev.detected and ev.missed and ev.delay_s == pytest.approx(1.5 + (P - 1) * DT)
    assert s.kinds["gain"].missed_detection_rate == 1.0
    assert s.kinds["gain"].detection_delay_median_s == pytest.approx(1.52)
    assert s.kinds["gain"].isolation_accuracy == 1.0


def test_detection_exactly_at_the_deadline_is_in_time() -> None:
    truth = make_truth(kinds=("dead", "none"), onset_steps=(100, 0))
    out = silent(300)
    alarm_from(out, 0, 100 + 50 - (P - 1), "dead")  # persistence met at onset + 0.5 s
    s = score([(truth, out)])
    assert s.events[0].delay_s == pytest.approx(0.5)
    assert not s.events[0].missed


def test_persistence_counts_from_the_onset_and_pre_onset_run_is_a_false_alarm() -> None:
    truth = make_truth(kinds=("bias", "none"), onset_steps=(100, 0))
    out = silent(300)
    alarm_from(out, 0, 95, "bias")  # on 5 steps before the onset, and stays on
    s = score([(truth, out)])
    assert s.events[0].delay_s == pytest.approx((P - 1) * DT)
    assert s.healthy.false_alarms == 1


def test_alarm_run_before_onset_is_not_a_detection() -> None:
    truth = make_truth(kinds=("bias", "none"), onset_steps=(100, 0))
    out = silent(300)
    alarm_from(out, 0, 90, "bias", stop=101)  # persistent before the onset, 1 step after it
    alarm_from(out, 0, 150, "bias")
    s = score([(truth, out)])
    assert s.events[0].delay_s == pytest.approx(0.5 + (P - 1) * DT)
    assert s.healthy.false_alarms == 1


def test_false_alarms_on_a_healthy_car() -> None:
    n = 36000  # 360 s = 0.1 h
    truth = make_truth(n=n, kinds=("none", "none"))
    out = silent(n)
    alarm_from(out, 0, 1000, "bias", stop=1000 + P)  # persistent (exactly P steps)
    alarm_from(out, 1, 20000, "gain", stop=20010)  # persistent
    alarm_from(out, 0, 30000, "gain", stop=30000 + P - 1)  # too short
    s = score([(truth, out)])
    assert s.healthy.false_alarms == 2
    assert s.healthy.car_hours == pytest.approx(0.1)
    assert s.healthy.false_alarms_per_hour == pytest.approx(20.0)
    assert s.events == () and s.confusion_matrix.sum() == 0


def test_car_level_false_alarm_counts_once() -> None:
    truth = make_truth(n=500, kinds=("none", "none"))
    out = silent(500)
    alarm_from(out, 0, 100, "bias", stop=106)  # overlapping runs on both actuators: one
    alarm_from(out, 1, 103, "bias", stop=110)
    alarm_from(out, 0, 200, "bias", stop=203)  # touching runs: one
    alarm_from(out, 1, 203, "bias", stop=206)
    alarm_from(out, 0, 300, "bias", stop=302)  # two short runs, together 4 steps: none
    alarm_from(out, 1, 302, "bias", stop=304)
    s = score([(truth, out)])
    assert s.healthy.false_alarms == 2


def test_false_alarms_after_the_onset_are_not_counted_and_time_stops_at_onset() -> None:
    truth = make_truth(n=1000, kinds=("none", "gain"), onset_steps=(0, 400))
    out = perfect(truth)
    alarm_from(out, 0, 600, "bias", stop=620)  # wrong-actuator alarm on a faulty car
    s = score([(truth, out)])
    assert s.healthy.false_alarms == 0
    assert s.healthy.car_hours == pytest.approx(4.01 / 3600)


def test_false_alarm_rate_pooled_over_cars() -> None:
    healthy = make_truth(n=1000, kinds=("none", "none"))  # 10 s
    faulty = make_truth(n=1000, kinds=("drift", "none"), onset_steps=(499, 0))  # healthy 5 s
    out_h = silent(1000)
    alarm_from(out_h, 1, 10, "bias", stop=20)
    out_f = perfect(faulty)
    alarm_from(out_f, 1, 100, "bias", stop=110)
    s = score([(healthy, out_h), (faulty, out_f)])
    assert s.n_episodes == 2
    assert s.healthy.false_alarms == 2
    assert s.healthy.car_hours == pytest.approx(15.0 / 3600)
    assert s.healthy.false_alarms_per_hour == pytest.approx(2 / (15.0 / 3600))


def test_confusion_wrong_actuator_and_wrong_kind() -> None:
    t1 = make_truth(kinds=("bias", "none"), onset_steps=(100, 0))
    o1 = silent(300)
    alarm_from(o1, 1, 100, "bias")  # blames the healthy rear actuator
    t2 = make_truth(kinds=("stuck", "none"), onset_steps=(100, 0))
    o2 = silent(300)
    alarm_from(o2, 0, 100, "gain")  # right actuator, wrong kind
    t3 = make_truth(kinds=("none", "dead"), onset_steps=(0, 100))
    o3 = silent(300)
    o3["alarm"][100:, 1] = True  # alarms without a kind: "none"
    s = score([(t1, o1), (t2, o2), (t3, o3)])
    assert s.confusion_labels == confusion_labels()
    assert len(s.confusion_labels) == 2 * len(KIND_NAMES)
    assert cell(s, "bias@front", "bias@rear") == 1
    assert cell(s, "stuck@front", "gain@front") == 1
    assert cell(s, "dead@rear", "none@rear") == 1
    assert s.confusion_matrix.sum() == 3
    assert s.kinds["bias"].isolation_accuracy == 0.0
    assert s.kinds["stuck"].isolation_accuracy == 0.0
    assert s.kinds["dead"].isolation_accuracy == 0.0
    assert s.kinds["bias"].missed_detection_rate == 1.0  # the front alarm never rose
    assert s.kinds["stuck"].missed_detection_rate == 0.0  # detection needs no right kind
    assert s.kinds["dead"].missed_detection_rate == 0.0
    assert s.healthy.false_alarms == 0  # the rear alarm rose after the front onset
    with pytest.raises(ValueError):
        s.confusion_matrix[0, 0] = 1  # read-only


def test_isolation_verdict_is_at_the_last_step() -> None:
    truth = make_truth(kinds=("gain", "none"), onset_steps=(100, 0))
    out = perfect(truth)
    out["kind"][-1, 0] = code("drift")
    s = score([(truth, out)])
    assert s.events[0].predicted == "drift@front" and s.kinds["gain"].isolation_accuracy == 0.0
    out = perfect(truth)
    out["alarm"][-1, 0] = False
    assert score([(truth, out)]).events[0].predicted == "none@front"


def test_kind_probs_argmax() -> None:
    truth = make_truth(n=300, kinds=("none", "intermittent"), onset_steps=(0, 100))
    ref = perfect(truth)
    probs = np.zeros((300, 2, len(KIND_NAMES)))
    probs[:, :, 0] = 1.0
    probs[100:, 1, :] = 0.05
    probs[100:, 1, code("intermittent")] = 0.7
    out = {k: v for k, v in ref.items() if k != "kind"}
    out["kind_probs"] = probs
    s = score([(truth, out)])
    assert s.kinds["intermittent"].isolation_accuracy == 1.0
    assert s.events[0].predicted == "intermittent@rear"
    probs2 = probs.copy()
    probs2[-1, 1, :] = 0.05
    probs2[-1, 1, code("gain")] = 0.7
    out["kind_probs"] = probs2
    assert score([(truth, out)]).events[0].predicted == "gain@rear"


def test_estimation_rmse_of_a_known_constant_error() -> None:
    truth = make_truth(n=300, kinds=("gain", "none"), onset_steps=(100, 0))
    out = perfect(truth)
    out["effectiveness"][:, 0] -= 0.1
    out["bias_n"][:, 0] += 20.0
    out["effectiveness"][100:150, 0] = -5.0  # before onset + settle_s: left out
    s = score([(truth, out)])
    assert s.kinds["gain"].effectiveness_rmse == pytest.approx(0.1)
    assert s.kinds["gain"].bias_rmse_n == pytest.approx(20.0)


def test_estimation_rmse_pools_the_samples_of_a_kind() -> None:
    ta = make_truth(n=300, kinds=("stuck", "none"), onset_steps=(100, 0))  # 150 settled steps
    tb = make_truth(n=400, kinds=("none", "stuck"), onset_steps=(0, 100))  # 250 settled steps
    oa, ob = perfect(ta), perfect(tb)
    oa["bias_n"][:, 0] += 10.0
    ob["bias_n"][:, 1] -= 30.0
    ob["effectiveness"][:, 1] += 0.2
    s = score([(ta, oa), (tb, ob)])
    assert s.kinds["stuck"].events == 2
    assert s.kinds["stuck"].bias_rmse_n == pytest.approx(math.sqrt((150 * 100 + 250 * 900) / 400))
    assert s.kinds["stuck"].effectiveness_rmse == pytest.approx(math.sqrt(250 * 0.04 / 400))


def test_both_actuators_faulty_are_two_events() -> None:
    truth = make_truth(n=400, kinds=("dead", "bias"), onset_steps=(100, 150))
    out = perfect(truth)
    s = score([(truth, out)])
    assert [(e.kind, e.actuator) for e in s.events] == [("dead", 0), ("bias", 1)]
    assert s.kinds["dead"].events == 1 and s.kinds["bias"].events == 1
    assert s.kinds["dead"].isolation_accuracy == 1.0 and s.kinds["bias"].isolation_accuracy == 1.0
    assert s.healthy.car_hours == pytest.approx(1.01 / 3600)
    # the other (faulty) actuator's alarm is not read as a wrong-actuator verdict
    out["alarm"][:, 0] = False
    s = score([(truth, out)])
    assert s.events[0].predicted == "none@front" and s.events[1].predicted == "bias@rear"


def test_delay_statistics_over_events() -> None:
    pairs = []
    for late in (0, 10, 20, 30, 40):
        truth = make_truth(n=300, kinds=("bias", "none"), onset_steps=(100, 0))
        out = silent(300)
        alarm_from(out, 0, 100 + late, "bias")
        pairs.append((truth, out))
    pairs.append((make_truth(n=300, kinds=("bias", "none")), silent(300)))
    s = score(pairs)
    delays = np.array([0.0, 0.1, 0.2, 0.3, 0.4]) + (P - 1) * DT
    b = s.kinds["bias"]
    assert b.events == 6
    assert b.detection_delay_median_s == pytest.approx(np.median(delays))
    assert b.detection_delay_p95_s == pytest.approx(np.percentile(delays, 95))
    assert b.missed_detection_rate == pytest.approx(1 / 6)


def test_unsettled_censored_and_unobserved_events() -> None:
    # onset 0.3 s before the end: neither settled (0.5 s) nor decidable (deadline 1.0 s)
    t1 = make_truth(n=300, kinds=("gain", "none"), onset_steps=(270, 0))
    s = score([(t1, silent(300))])
    g = s.kinds["gain"]
    assert (g.events, g.n_unsettled, g.n_censored) == (1, 1, 1)
    assert g.missed_detection_rate is None and g.isolation_accuracy is None and g.effectiveness_rmse is None
    ev = s.events[0]
    assert not ev.detected and not ev.missed and ev.censored and not ev.settled and ev.isolated is None
    # detected but not settled: the delay counts, isolation does not
    s = score([(t1, perfect(t1))])
    assert s.kinds["gain"].missed_detection_rate == 0.0 and s.kinds["gain"].n_censored == 0
    assert s.kinds["gain"].isolation_accuracy is None and s.confusion_matrix.sum() == 0
    # onset after the end of the episode: no event, the whole episode is healthy time
    t2 = make_truth(n=300, kinds=("gain", "none"), onset_steps=(0, 0))
    t2["fault_onset"] = np.array([5.0, 0.0])
    t2["fault_active"][:] = False
    t2["fault_effectiveness"][:] = 1.0
    s = score([(t2, silent(300))])
    assert s.events == () and s.kinds["gain"].events == 0
    assert s.healthy.car_hours == pytest.approx(3.0 / 3600)


def test_int_alarm_and_float_codes_accepted() -> None:
    truth = make_truth(kinds=("bias", "none"))
    ref = score([(truth, perfect(truth))]).to_json_dict()
    out = perfect(truth)
    out["alarm"] = out["alarm"].astype(np.int64)
    out["kind"] = out["kind"].astype(np.float64)
    truth2 = dict(truth, fault_kind=truth["fault_kind"].astype(np.float64))
    assert score([(truth2, out)]).to_json_dict() == ref


def test_inputs_unchanged() -> None:
    truth = make_truth(n=400, kinds=("stuck", "gain"), onset_steps=(100, 200))
    out = perfect(truth)
    out["effectiveness"] += 0.05
    out["alarm"] = out["alarm"].astype(np.int8)
    before = copy.deepcopy((truth, out))
    score([(truth, out)])
    for got, want in zip((truth, out), before, strict=True):
        assert got.keys() == want.keys()
        for k in got:
            assert got[k].dtype == want[k].dtype and np.array_equal(got[k], want[k]), k


def test_json_round_trip_and_exact_keys() -> None:
    truth = make_truth(n=400, kinds=("stuck", "gain"), onset_steps=(100, 200))
    s = score([(truth, perfect(truth)), (make_truth(n=100, kinds=("none", "none")), silent(100))])
    d = s.to_json_dict()
    assert json.loads(json.dumps(d, allow_nan=False)) == d
    assert set(d) == {"healthy", "kinds", "confusion", "config"}
    assert set(d["healthy"]) == {"false_alarms_per_hour", "false_alarms", "car_hours"}
    assert list(d["kinds"]) == list(KIND_NAMES[1:])
    assert set(d["kinds"]["gain"]) == {
        "events",
        "detection_delay_median_s",
        "detection_delay_p95_s",
        "missed_detection_rate",
        "isolation_accuracy",
        "effectiveness_rmse",
        "bias_rmse_n",
    }
    assert d["kinds"]["bias"]["detection_delay_median_s"] is None
    assert type(d["kinds"]["gain"]["events"]) is int and type(d["healthy"]["false_alarms"]) is int
    assert type(d["kinds"]["gain"]["isolation_accuracy"]) is float
    assert len(d["confusion"]["matrix"]) == len(d["confusion"]["labels"]) == 14
    assert all(type(v) is int for row in d["confusion"]["matrix"] for v in row)
    assert d["config"] == {
        "persistence": 3,
        "deadline_s": {
            "gain": 1.0,
            "bias": 0.5,
            "stuck": 0.5,
            "dead": 0.5,
            "intermittent": 2.0,
            "drift": 3.0,
        },
        "settle_s": 0.5,
    }


def test_markdown_table() -> None:
    truth = make_truth(kinds=("bias", "none"))
    md = score([(truth, perfect(truth))]).markdown_table()
    lines = md.splitlines()
    assert lines[0].startswith("| kind | events |")
    assert "| bias | 1 | 0.020 | 0.020 | 0.0% | 100.0% | 0.000 | 0.0 |" in lines
    assert "| gain | 0 | – | – | – | – | – | – |" in lines
    assert lines[-1] == "False alarms: 0 in 0.000 healthy car-hours (0.00 per car-hour)."


def test_config() -> None:
    c = FdiConfig(persistence=5, deadline_s={"drift": 4.0}, settle_s=1)
    assert c.deadline_s["drift"] == 4.0 and c.deadline_s["gain"] == 1.0 and c.settle_s == 1.0
    with pytest.raises(TypeError):
        c.deadline_s["gain"] = 2.0  # type: ignore[index]
    truth = make_truth(kinds=("bias", "none"))
    s = score([(truth, perfect(truth))], c)
    assert s.events[0].delay_s == pytest.approx(4 * DT) and s.config is c


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"persistence": 0}, "persistence"),
        ({"persistence": 2.0}, "persistence"),
        ({"persistence": True}, "persistence"),
        ({"settle_s": -0.1}, "settle_s"),
        ({"settle_s": math.nan}, "settle_s"),
        ({"deadline_s": {"wobble": 1.0}}, "deadline_s"),
        ({"deadline_s": {"bias": 0.0}}, "deadline_s"),
        ({"deadline_s": {"bias": math.inf}}, "deadline_s"),
    ],
)
def test_config_errors(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        FdiConfig(**kwargs)


def _set(mapping: str, key: str, value):
    def edit(truth, out):
        (truth if mapping == "truth" else out)[key] = value(truth, out) if callable(value) else value

    return edit


def _del(mapping: str, key: str):
    def edit(truth, out):
        del (truth if mapping == "truth" else out)[key]

    return edit


def _poke(mapping: str, key: str, index, value, dtype=None):
    def edit(truth, out):
        m = truth if mapping == "truth" else out
        a = np.array(m[key], dtype=dtype)
        a[index] = value
        m[key] = a

    return edit


def _probs(truth, out):
    p = np.zeros((300, 2, len(KIND_NAMES)))
    p[:, :, 0] = 1.0
    out["kind_probs"] = p
    return p


def _probs_only(edit_probs):
    def edit(truth, out):
        p = _probs(truth, out)
        del out["kind"]
        edit_probs(p)

    return edit


_BAD = [
    ("missing truth key", _del("truth", "fault_onset"), r"truth: missing key 'fault_onset'"),
    ("missing output key", _del("output", "bias_n"), r"output: missing key 'bias_n'"),
    ("t 2-D", _set("truth", "t", lambda tr, o: tr["t"][:, None]), r"truth\['t'\]: expected shape \(T,\)"),
    ("t NaN", _poke("truth", "t", 5, np.nan), r"truth\['t'\].*NaN"),
    ("t not increasing", _poke("truth", "t", 5, 0.05), r"truth\['t'\].*strictly increasing"),
    ("t starts at 0", _poke("truth", "t", 0, 0.0), r"truth\['t'\].*> 0"),
    ("kind shape", _set("truth", "fault_kind", np.array([2])), r"truth\['fault_kind'\].*\(2,\)"),
    ("kind unknown", _poke("truth", "fault_kind", 1, 7), r"truth\['fault_kind'\].*unknown kind code 7"),
    ("kind fractional", _poke("truth", "fault_kind", 1, 0.5, float), r"truth\['fault_kind'\].*integers"),
    ("onset NaN", _poke("truth", "fault_onset", 1, np.nan), r"truth\['fault_onset'\].*NaN"),
    ("onset negative", _poke("truth", "fault_onset", 1, -1.0), r"truth\['fault_onset'\].*>= 0"),
    ("active shape", _set("truth", "fault_active", np.zeros((300, 3), bool)), r"fault_active'\].*\(T, 2\)"),
    (
        "active inconsistent",
        _poke("truth", "fault_active", (50, 0), True),
        r"truth\['fault_active'\].*step 50",
    ),
    ("active float", _poke("truth", "fault_active", 0, 0, float), r"truth\['fault_active'\].*bool"),
    (
        "eff NaN",
        _poke("truth", "fault_effectiveness", (3, 1), np.nan),
        r"truth\['fault_effectiveness'\].*NaN",
    ),
    ("bias inf", _poke("truth", "fault_bias_n", (3, 1), np.inf), r"truth\['fault_bias_n'\].*inf"),
    ("stuck shape", _set("truth", "fault_stuck_force_n", np.zeros(300)), r"fault_stuck_force_n'\].*\(T, 2\)"),
    ("stuck strings", _set("truth", "fault_stuck_force_n", np.full((300, 2), "x")), r"fault_stuck_force_n"),
    (
        "alarm shape",
        _set("output", "alarm", np.zeros((299, 2), bool)),
        r"output\['alarm'\].*\(T, 2\) = \(300, 2\)",
    ),
    ("alarm float", _poke("output", "alarm", 0, 0, float), r"output\['alarm'\].*bool"),
    ("alarm 2", _poke("output", "alarm", (0, 0), 2, np.int64), r"output\['alarm'\].*0/1"),
    ("out kind unknown", _poke("output", "kind", (9, 0), -1), r"output\['kind'\].*unknown kind code -1"),
    ("out kind 7", _poke("output", "kind", (9, 0), 7), r"output\['kind'\].*allowed 0\.\.6"),
    ("out kind bool", _set("output", "kind", np.zeros((300, 2), bool)), r"output\['kind'\]"),
    ("out eff NaN", _poke("output", "effectiveness", (9, 0), np.nan), r"output\['effectiveness'\].*NaN"),
    ("out bias inf", _poke("output", "bias_n", (9, 1), -np.inf), r"output\['bias_n'\].*inf"),
    ("both kinds", _set("output", "kind_probs", _probs), r"output: give exactly one.*got both"),
    ("no kind", _del("output", "kind"), r"output: give exactly one.*got neither"),
    ("probs sum", _probs_only(lambda p: p.__setitem__((4, 1, 1), 0.5)), r"output\['kind_probs'\].*sum to 1"),
    ("probs NaN", _probs_only(lambda p: p.__setitem__((4, 1, 1), np.nan)), r"output\['kind_probs'\].*NaN"),
    (
        "probs negative",
        _probs_only(lambda p: p.__setitem__((4, 1, 1), -0.5)),
        r"output\['kind_probs'\].*\[0, 1\]",
    ),
    (
        "probs K",
        _set("output", "kind_probs", np.ones((300, 2, 3)) / 3),
        r"output\['kind_probs'\].*\(T, 2, K=7\)",
    ),
]


@pytest.mark.parametrize(("edit", "match"), [b[1:] for b in _BAD], ids=[b[0] for b in _BAD])
def test_bad_input(edit, match: str) -> None:
    truth = make_truth(n=300, kinds=("bias", "none"), onset_steps=(100, 0))
    out = perfect(truth)
    edit(truth, out)
    if "kind_probs" in out and "kind" in out and "both" not in match:
        del out["kind"]
    with pytest.raises(ValueError, match=match) as e:
        score([(make_truth(kinds=("none", "none")), silent(300)), (truth, out)])
    assert str(e.value).startswith("episode 1: ")


def test_bad_episodes() -> None:
    with pytest.raises(ValueError, match="episodes: empty"):
        score([])
    truth = make_truth()
    with pytest.raises(ValueError, match=r"episode 0: must be a \(truth, output\) pair"):
        score([(truth, perfect(truth), None)])
    with pytest.raises(ValueError, match="truth: must be a mapping"):
        score([(None, perfect(truth))])


def _vector_infos(truths: list[dict[str, np.ndarray]], t_2d: bool = False) -> list[dict[str, np.ndarray]]:
    """Per-step vector-env infos of N cars (float codes and flags, as the raw info array has them)."""
    infos = []
    for i in range(len(truths[0]["t"])):
        t = np.array([tr["t"][i] for tr in truths])
        info = {
            "t": t[:, None] if t_2d else t,
            "fault_kind": np.stack([tr["fault_kind"] for tr in truths]).astype(np.float64),
            "fault_onset": np.stack([tr["fault_onset"] for tr in truths]),
            "fault_active": np.stack([tr["fault_active"][i] for tr in truths]).astype(np.float64),
            "force": np.zeros((len(truths), 2)),
        }
        for key in ("fault_effectiveness", "fault_bias_n", "fault_stuck_force_n"):
            info[key] = np.stack([tr[key][i] for tr in truths])
        infos.append(info)
    return infos


@pytest.mark.parametrize("t_2d", [False, True])
def test_stack_infos(t_2d: bool) -> None:
    truths = [make_truth(n=200, kinds=k, onset_steps=(50, 80)) for k in (("none", "none"), ("gain", "stuck"))]
    infos = _vector_infos(truths, t_2d)
    for car, want in enumerate(truths):
        got = stack_infos(infos, car)
        assert set(got) == set(want)
        for k in want:
            assert got[k].shape == want[k].shape and np.array_equal(got[k], want[k]), k
        assert got["fault_kind"].dtype == np.int64 and got["fault_active"].dtype == bool
    truth = stack_infos(infos, 1)
    s = score([(truth, perfect(truth))])
    assert [e.kind for e in s.events] == ["gain", "stuck"]


def test_stack_infos_errors() -> None:
    truths = [make_truth(n=20, kinds=("gain", "none"), onset_steps=(5, 0))]
    infos = _vector_infos(truths)
    with pytest.raises(ValueError, match="car: index 1 out of range"):
        stack_infos(infos, 1)
    with pytest.raises(ValueError, match="infos: empty"):
        stack_infos([], 0)
    broken = [dict(info) for info in infos]
    del broken[3]["fault_bias_n"]
    with pytest.raises(ValueError, match=r"infos\[3\]: missing key 'fault_bias_n'"):
        stack_infos(broken, 0)
    broken = [dict(info) for info in infos]
    broken[4]["fault_kind"] = np.array([[3.0, 0.0]])
    with pytest.raises(ValueError, match=r"infos\[4\]\['fault_kind'\].*changes"):
        stack_infos(broken, 0)
    broken = [dict(info) for info in infos]
    broken[2]["fault_effectiveness"] = np.ones((1, 3))
    with pytest.raises(ValueError, match=r"infos\[2\]\['fault_effectiveness'\].*\(N, 2\)"):
        stack_infos(broken, 0)
