"""The open-loop bound of gain scheduling (halfcar_gym.gain_scheduling.open_loop): a block-constant action
sequence per episode, searched by CMA-ES."""

from dataclasses import replace

import numpy as np
import pytest

from halfcar_gym import evaluate as ev
from halfcar_gym import scenarios
from halfcar_gym.gain_scheduling import constants as gc
from halfcar_gym.gain_scheduling.constants import _SequenceTable
from halfcar_gym.gain_scheduling.open_loop import open_loop_bound
from halfcar_gym.policies import ConstantGainPolicy

ENV_ID = "halfcar_gym/HalfCarGainBench-v0"


def test_a_constant_sequence_is_the_constant_policy_bit_for_bit():
    sc = replace(scenarios.load("paper-fault")[0], duration=1.0)
    const = (-0.5, 0.25, 0.5, -1.0)
    table = _SequenceTable(np.tile(np.array(const), (2, 7, 1)), 15, "gains_damper")
    assert table.env_kwargs["gain_schedule"] == "gains_damper"
    kw = {"env_overrides": table.env_kwargs, "env_id": ENV_ID}
    a = ev.run_env(table, [(sc, [3, 4])], **kw)[0]
    b = ev.run_env(ConstantGainPolicy(const), [(sc, [3, 4])], **kw)[0]
    assert [r["cost"] for r in a] == [r["cost"] for r in b]


def test_the_table_plays_block_t_over_k_and_holds_the_last_block():
    seq = np.arange(2 * 3 * 2, dtype=np.float64).reshape(2, 3, 2) / 20.0 - 0.3
    table = _SequenceTable(seq, 4, "gains")
    state, played = None, []
    for _ in range(14):
        a, state = table.predict(np.zeros((2, 16)), state)
        played.append(a)
    assert state == 14
    for t, a in enumerate(played):
        np.testing.assert_array_equal(a, seq[:, min(t // 4, 2)].astype(np.float32))


def test_the_bound_is_never_worse_than_its_start_and_rescores_exactly():
    sc = replace(scenarios.load("paper-healthy")[0], name="short", duration=0.5)
    start = (-1.0, -1.0, 0.0, 0.0)
    b = open_loop_bound(
        [sc], [700, 701], "gains_damper", start=start, block=0.1, duration=0.5, generations=3, popsize=4
    )
    assert b.runs == [("short", 700), ("short", 701)]
    assert b.sequences.shape == (2, 5, 4) and np.all(np.abs(b.sequences) <= 1.0)
    assert b.evaluations == 2 + 3 * 2 * 4 and len(b.history) == 4
    assert np.all(b.cost <= b.start_cost) and np.any(b.cost < b.start_cost)
    assert b.history[0] >= b.history[-1]
    # The start is the constant policy's cost; the found sequence, replayed alone, its own cost.
    kw = {"env_overrides": gc.env_overrides("gains_damper"), "env_id": ENV_ID}
    const = ev.run_env(ConstantGainPolicy(start), [(sc, [700, 701])], **kw)[0]
    assert [r["cost"] for r in const] == pytest.approx(b.start_cost.tolist(), rel=1e-12)
    for k, seed in enumerate((700, 701)):
        again = ev.run_env(_SequenceTable(b.sequences[k : k + 1], 10, "gains_damper"), [(sc, [seed])], **kw)
        assert again[0][0]["cost"] == pytest.approx(b.cost[k], rel=1e-12)
    passive = gc.passive_costs([("", sc, [700, 701])], 0.01)[0]
    np.testing.assert_allclose(b.ratio, b.cost / passive, rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"start": (0.0, 0.0)}, "start"),
        ({"start": (0.0, 0.0, 0.0, 1.5)}, "start"),
        ({"block": 0.015}, "block"),
        ({"block": 0.0}, "block"),
        ({"popsize": 1}, "popsize"),
        ({"generations": 0}, "generations"),
    ],
)
def test_bad_input_raises_naming_the_field(kwargs, message):
    sc = replace(scenarios.load("paper-healthy")[0], duration=0.2)
    args = {"start": (0.0, 0.0, 0.0, 0.0), **kwargs}
    with pytest.raises(ValueError, match=message):
        open_loop_bound([sc], [700], "gains_damper", duration=0.2, **args)
