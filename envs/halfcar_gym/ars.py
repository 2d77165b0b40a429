"""Augmented random search with its candidates side by side: :class:`VectorARS`.

sb3-contrib's ARS (Mania et al. 2018, "Simple random search provides a competitive approach to
reinforcement learning") evaluates its ``2 n_delta`` candidate policies one after another, each
for ``n_eval_episodes`` episodes on the whole vector env. :class:`VectorARS` is that algorithm
(the same update, schedules, logging, saving and loading; ``sb3_contrib.ARS.load`` reads its
files) with one change, how the candidates are evaluated:

* every candidate drives its own cars in one rollout of the vector env: car ``c`` runs candidate
  ``c mod 2 n_delta``, so ``n_envs`` must be a multiple of ``2 n_delta`` and each candidate's
  return is the sum over its ``n_envs / (2 n_delta)`` cars (and ``n_eval_episodes`` rounds);
* the two candidates of a direction, ``w + δ`` and ``w − δ``, drive the same roads (common random
  numbers), so their difference measures the direction and not the roads. This needs a VecEnv
  whose ``seed`` takes one seed per car (:class:`halfcar_gym.sb3.HalfCarSB3VecEnv` does); with
  another VecEnv the cars keep their own roads and a warning says so. The roads' seeds are drawn
  from the learner's seeded (torch) generator in ``[2**40, 2**62)``, above every evaluation and benchmark
  seed the package uses.

A candidate is one episode per car, so the env's episode length (``max_episode_steps``) is the
rollout horizon of an iteration.
"""

from __future__ import annotations

import warnings

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import ARS
from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["ROAD_SEED_RANGE", "VectorARS"]

#: The training roads' seeds: drawn uniformly from this range, disjoint from the evaluation
#: (500000+), rough-tier (880000+), benchmark (0-99) and PPO training (1000000 (S + 1) + i) seeds.
ROAD_SEED_RANGE = (2**40, 2**62)


class VectorARS(ARS):
    """sb3-contrib's :class:`~sb3_contrib.ARS` with every candidate on its own cars in one
    rollout, and each direction's pair of candidates on the same roads (module docstring).
    Takes ARS's arguments; with ``async_eval`` (multiprocess evaluation) or an observation that
    is not a ``Box``, the candidates are evaluated by ARS's own code, one after another."""

    def _setup_model(self) -> None:
        super()._setup_model()
        n = None if self.env is None else self.env.num_envs
        if n is not None and self._side_by_side() and n % self.pop_size:
            raise ValueError(
                f"n_envs = {n}: expected a multiple of 2 x n_delta = {self.pop_size} (each "
                "candidate drives n_envs / (2 n_delta) cars)"
            )

    def _side_by_side(self) -> bool:
        return isinstance(self.observation_space, spaces.Box)

    def evaluate_candidates(
        self, candidate_weights: th.Tensor, callback: BaseCallback, async_eval=None
    ) -> th.Tensor:
        """The return of each of the ``2 n_delta`` candidates (rows of ``candidate_weights``)."""
        if async_eval is not None or not self._side_by_side():
            return super().evaluate_candidates(candidate_weights, callback, async_eval)
        env, n, pop = self.env, self.env.num_envs, self.pop_size
        reps = n // pop
        forward = self._batched_forward(candidate_weights, reps)
        returns = th.zeros(pop, device=self.device)
        self.ep_info_buffer = []
        callback.on_rollout_start()
        for _ in range(self.n_eval_episodes):
            obs = self._reset_on_paired_roads()
            ret, length = np.zeros(n), np.zeros(n, dtype=np.int64)
            running = np.ones(n, dtype=bool)
            while running.any():
                with th.no_grad():
                    actions = forward(obs)
                obs, rewards, dones, _ = env.step(actions)
                ret[running] += rewards[running]
                length[running] += 1
                running &= ~dones
                self.num_timesteps += n
                callback.on_step()
            total = ret + self.alive_bonus_offset * length
            returns += th.as_tensor(total.reshape(reps, pop).sum(0), dtype=returns.dtype, device=self.device)
            self._mimic_monitor_wrapper(ret, length)
        callback.on_rollout_end()
        return returns

    def _reset_on_paired_roads(self) -> np.ndarray:
        """Reset every car; the cars of candidates ``k`` and ``k + n_delta`` share a road."""
        n, n_delta = self.env.num_envs, self.n_delta
        # torch's generator, which the learner's seed seeds (as it does ARS's directions).
        base = int(th.randint(ROAD_SEED_RANGE[0], ROAD_SEED_RANGE[1] - n, (1,), dtype=th.int64))
        car = np.arange(n)
        seeds = base + car % n_delta + (car // (2 * n_delta)) * n_delta
        if not getattr(self, "_roads_unpaired", False):
            try:
                self.env.seed([int(s) for s in seeds])
            except TypeError:  # a VecEnv whose seed takes one int
                self._roads_unpaired = True
                warnings.warn(
                    f"{type(self.env.unwrapped).__name__}.seed takes no per-car seeds: each candidate "
                    "of a pair drives its own roads",
                    stacklevel=3,
                )
        return self.env.reset()

    def _batched_forward(self, candidate_weights: th.Tensor, reps: int):
        """``obs (n_envs, obs_dim) -> actions (n_envs, act_dim)`` with car ``c`` on candidate
        ``c mod 2 n_delta``, as the policy's ``predict`` gives them (clipped, or unscaled if the
        policy squashes)."""
        policy, pop = self.policy, self.pop_size
        params, start = {}, 0
        for name, p in policy.named_parameters():
            rows = candidate_weights[:, start : start + p.numel()]
            params[name] = rows.reshape(pop, *p.shape).to(self.device)
            start += p.numel()
        layers = _batched_layers(policy, params)
        box = isinstance(self.action_space, spaces.Box)
        discrete = isinstance(self.action_space, spaces.Discrete)

        def forward(obs: np.ndarray) -> np.ndarray:
            o = th.as_tensor(obs, dtype=th.float32, device=self.device).reshape(reps, pop, -1)
            x = o.transpose(0, 1)  # (pop, reps, obs_dim): candidate k's cars in row k
            for layer in layers:
                x = layer(x)
            if discrete:
                x = th.argmax(x, dim=-1)
            a = x.transpose(0, 1).reshape(reps * pop, *self.action_space.shape).cpu().numpy()
            if box:
                if policy.squash_output:
                    return policy.unscale_action(a)
                return np.clip(a, self.action_space.low, self.action_space.high)
            return a

        return forward


def _batched_layers(policy, params: dict[str, th.Tensor]) -> list:
    """The layers of an ARS policy (flatten, then ``action_net``'s linear layers and parameter-free
    activations) as functions of ``(pop, batch, features)`` with candidate ``k``'s weights in row
    ``k`` of ``params``; TypeError for a layer of another kind."""
    from torch import nn

    layers = []
    for i, module in enumerate(policy.action_net):
        if isinstance(module, nn.Linear):
            w = params[f"action_net.{i}.weight"].transpose(1, 2)  # (pop, in, out)
            b = params.get(f"action_net.{i}.bias")
            if b is None:
                layers.append(lambda x, w=w: th.bmm(x, w))
            else:
                layers.append(lambda x, w=w, b=b: th.baddbmm(b[:, None], x, w))
        elif next(module.parameters(), None) is None:
            layers.append(module)
        else:
            kind = type(module).__name__
            raise TypeError(f"VectorARS: action_net[{i}] ({kind}) is neither linear nor parameter-free")
    return layers
