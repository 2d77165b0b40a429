"""Gain scheduling without a learner: what fixed or searched schedules of the sliding-mode law's
gains (gain mode) can buy, as yardsticks for the learned schedulers.

* :mod:`~halfcar_gym.gain_scheduling.constants`: the constant action chosen on training seeds
  (the honest baseline) and the clairvoyant constant per scenario;
* :mod:`~halfcar_gym.gain_scheduling.search`: a schedule linear in features of the observation,
  searched by CMA-ES;
* :mod:`~halfcar_gym.gain_scheduling.open_loop`: the open-loop bound, a block-constant action
  sequence per episode chosen with the road and the fault known in advance.
"""
