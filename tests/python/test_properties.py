"""Property-based tests of the Python API (hypothesis): random sequences of make, reset, step,
set_attr, copy and pickle with valid and invalid inputs. Whatever the sequence: no crash, every
observation finite and inside the observation space, rewards finite, and a rejected call leaves
the whole state (the snapshot bytes) exactly as it was."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

import halfcar_gym as hg

ENV_ID = "halfcar_gym/HalfCar-v0"

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
finite_actions = st.floats(-3.0, 3.0, allow_nan=False)


class VectorEnvMachine(RuleBasedStateMachine):
    env = None

    @initialize(
        n=st.integers(1, 4),
        mode=st.sampled_from(["force", "gain"]),
        preview=st.integers(0, 3),
        observe_fault=st.booleans(),
        faults=st.sampled_from([None, "sampler", "fixed"]),
        autoreset=st.sampled_from(list(AutoresetMode)),
        steps=st.integers(2, 25),
        period=st.sampled_from([0.002, 0.01]),
    )
    def make(self, n, mode, preview, observe_fault, faults, autoreset, steps, period):
        fault = {"sampler": hg.FaultSampler(), "fixed": hg.Fault.dead(True, False, onset=0.01), None: None}[
            faults
        ]
        self.env = gym.make_vec(
            ENV_ID,
            num_envs=n,
            vectorization_mode="vector_entry_point",
            action_mode=mode,
            preview=preview,
            observe_fault=observe_fault,
            faults=fault,
            autoreset_mode=autoreset,
            max_episode_steps=steps,
            control_period=period,
            road=hg.Road.iso8608("D", 20.0),
        )
        self.n = n
        self.has_reset = False
        self.ended = np.zeros(n, dtype=bool)
        self.obs = None

    def _state(self):
        return self.env.unwrapped._engine.core.get_state()

    def _rejected(self, call, *errors):
        before = self._state()
        with pytest.raises(errors):
            call()
        assert self._state() == before, "a rejected call changed the state"

    @rule(seed=st.one_of(st.none(), st.integers(0, 2**40)), partial=st.booleans(), data=st.data())
    def reset(self, seed, partial, data):
        options = None
        if partial and self.has_reset:
            mask = np.array(data.draw(st.lists(st.booleans(), min_size=self.n, max_size=self.n)))
            if not mask.any():
                return
            options = {"reset_mask": mask}
            self.ended[mask] = False
        else:
            self.ended[:] = False
        self.obs, _ = self.env.reset(seed=seed, options=options)
        self.has_reset = True

    @rule(
        bad=st.sampled_from(["seed", "mask_shape", "mask_dtype", "option"]),
        value=st.one_of(st.integers(-5, -1), st.just(2**64), st.text(max_size=3)),
    )
    @precondition(lambda self: self.has_reset)
    def bad_reset(self, bad, value):
        options = {
            "seed": None,
            "mask_shape": {"reset_mask": np.ones(self.n + 1, dtype=bool)},
            "mask_dtype": {"reset_mask": np.ones(self.n, dtype=np.int64)},
            "option": {"weather": value},
        }[bad]
        seed = value if bad == "seed" else None
        self._rejected(lambda: self.env.reset(seed=seed, options=options), ValueError)

    @rule(data=st.data())
    def step(self, data):
        actions = np.array(
            data.draw(st.lists(st.tuples(finite_actions, finite_actions), min_size=self.n, max_size=self.n))
        )
        if not self.has_reset:
            self._rejected(lambda: self.env.step(actions), ResetNeeded)
            return
        if self.env.unwrapped.autoreset_mode == AutoresetMode.DISABLED and self.ended.any():
            self._rejected(lambda: self.env.step(actions), ValueError)
            self.ended[:] = False
            self.obs, _ = self.env.reset()
            return
        obs, reward, term, trunc, info = self.env.step(actions)
        assert np.all(np.isfinite(reward))
        assert info["t"].shape == (self.n,)
        if self.env.unwrapped.autoreset_mode == AutoresetMode.SAME_STEP and (term | trunc).any():
            for i in np.flatnonzero(term | trunc):
                assert info["final_obs"][i] in self.env.single_observation_space
        self.ended = term | trunc
        self.obs = obs

    @rule(value=floats, shape=st.sampled_from(["ok", "wrong"]))
    @precondition(lambda self: self.has_reset)
    def bad_step(self, value, shape):
        actions = np.zeros((self.n, 2)) if shape == "ok" else np.zeros((self.n + 1, 3))
        if shape == "ok":
            if np.isfinite(value):
                return
            actions[self.n - 1, 1] = value
        self._rejected(lambda: self.env.step(actions), ValueError)

    @rule(severity=floats)
    def set_severity(self, severity):
        has_sampler = self.env.unwrapped.fault_severity is not None
        if has_sampler and 0.0 <= severity <= 1.0:
            self.env.unwrapped.fault_severity = severity
            assert self.env.unwrapped.fault_severity == severity
        else:
            self._rejected(lambda: setattr(self.env.unwrapped, "fault_severity", severity), ValueError)

    @rule(how=st.sampled_from(["deepcopy", "pickle", "state"]), keep=st.booleans())
    def copy_env(self, how, keep):
        if how == "deepcopy":
            twin = copy.deepcopy(self.env)
        elif how == "pickle":
            twin = pickle.loads(pickle.dumps(self.env))
        else:
            twin = self.env
            state = self.env.unwrapped.get_state()
        assert twin.unwrapped._engine.core.get_state() == self._state()
        if how == "state":
            self.env.unwrapped.set_state(state)
        if keep:
            self.env = twin

    @invariant()
    def observations_are_finite_and_in_space(self):
        if self.obs is not None:
            assert np.all(np.isfinite(self.obs))
            assert self.obs in self.env.observation_space


VectorEnvMachine.TestCase.settings = settings(
    max_examples=60,
    stateful_step_count=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
TestVectorEnvMachine = VectorEnvMachine.TestCase


@given(
    preview=st.one_of(st.integers(-3, 70), floats),
    period=st.one_of(floats, st.integers(-1, 3)),
    steps=st.one_of(st.integers(-2, 5), floats),
    mode=st.sampled_from(["force", "gain", "torque", 3]),
)
@settings(max_examples=80, deadline=None)
def test_bad_make_kwargs_raise_value_error_and_good_ones_make_a_working_env(preview, period, steps, mode):
    try:
        # The class itself: gymnasium.make intercepts max_episode_steps (TimeLimit) and types it.
        env = hg.envs.HalfCarEnv(
            preview=preview, control_period=period, max_episode_steps=steps, action_mode=mode
        )
    except ValueError:
        return
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space
    obs, reward, *_ = env.step(env.action_space.sample())
    assert obs in env.observation_space and np.isfinite(reward)
