"""The benchmark: every reference controller, the simple baselines and every shipped agent on the
same cars, roads and faults, through the same native vector env, so that every one has the same
episode cost.

    halfcar-gym benchmark [--quick] [--suite a,b] [--out DIR] [--periods 0.01,0.002] [--seeds N]
                          [--agents a,b|all|none] [--policies a,b] [--duration S] [--no-figures]

    >>> from halfcar_gym import benchmark
    >>> result = benchmark.run(["paper-healthy"], seeds=[0, 1], duration=1.0, agents=None)
    >>> print(result.markdown(0.01, "paper-healthy"))
    >>> benchmark.write(result, "benchmark-results")

Setting. The env is the benchmark env (``_registration.BENCHMARK_ENV_ID``,
``halfcar_gym/HalfCarBench-v0``; gain mode: the same env with ``action_mode="gain"``, i.e.
``BENCHMARK_GAIN_ENV_ID``): ``BENCHMARK_KWARGS`` of ``_registration`` (control
every 10 ms), each scenario's road, faults and parameters, an episode of the scenario's duration,
``terminate_on_travel=False`` (so every run lasts the whole duration and no termination penalty
enters the cost), no domain randomisation, and the benchmark env's reward
(``BENCHMARK_KWARGS["reward_weights"]``) for everyone, agents trained on another reward included.
The main control period is 10 ms; every policy is also run at 2 ms (``periods``).

Policies (labels):

* force mode: ``passive``, ``skyhook`` (:class:`~halfcar_gym.policies.SkyhookPolicy`, from the
  observation), the optimum ``lqr`` (privileged: the plant state and the front road's heights
  over the wheelbase delay) and its privileged variants ``lqr_preview`` (0.1 s of the road ahead),
  ``lqr_fault_aware`` (told the true faults) and ``lqr_independent_road`` (the earlier design,
  which takes the rear road as independent of the front), ``lqg`` (a Kalman filter on the sensor
  observation feeding the optimum's gain: the optimum for what the sensors see, not privileged),
  ``smc``, ``fosmc``, ``rbf_fosmc``,
  ``rbf_fosmc_ftc`` (:class:`~halfcar_gym.ReferencePolicy`, privileged state), ``gasmc``,
  ``psftc`` (``ReferencePolicy(env, "smc", params)`` with the tuned parameters of
  :func:`halfcar_gym.baselines.load_baseline`);
* gain mode: ``rbf_gain`` (:class:`~halfcar_gym.RbfGainScheduler`), ``fosmc_lqr_damper`` (the
  law's default gains, the damper weight per corner chosen each period to bring the law's force
  nearest the optimum ``lqr``'s: the clipped-optimal scheduler, privileged),
  ``fosmc_lqr_fault_aware_damper`` (the same tracking ``lqr_fault_aware``: also told the faults)
  and the best constant action
  of each action set, ``const_gain`` (the two switching gains) and ``const_gain_damper`` (those and
  the damper weight per corner, ``gain_schedule="gains_damper"``): chosen per control period by
  coordinate search on a G-level grid per action (``const_gain_grid_size``, default 5) over the
  scenarios of every suite being run, with their faults, on the tuning seeds 900..903 (disjoint
  from the suites' seeds, 5 s runs), minimising the mean over suites of cost / passive
  (:mod:`halfcar_gym.gain_scheduling.constants`); cached in ``DIR/const_gain_choice.json``;
* every shipped agent (:func:`halfcar_gym.agents.list`), each in its own env
  (``agent.env_kwargs``: action mode, observation, preview, ...; the scenario and the benchmark's
  reward on top) and only at its own control period (reported as "not run" at the others).

Suites (default ``paper-healthy``, ``paper-fault``, ``random-faults``) with their own seeds (small
integers; training uses seeds >= 500000) and durations (10 s). ``quick=True`` (``--quick``) reduces
this to seeds 0, 1, 2 (:data:`QUICK_SEEDS`), 5 s runs (:data:`QUICK_DURATION`) and, in suites with
several scenarios of one fault kind (``random-faults``), one scenario per kind (the one whose
faults start earliest), so every fault kind is still covered; the policies are the same.

Statistics (:mod:`.stats`) over the runs (scenario × seed) of a group: mean, 95 % CI of the mean (Student t),
the paired change against ``rbf_fosmc_ftc`` ``100 (x − r)/r`` per run (negative = lower than
``rbf_fosmc_ftc``) with its 95 % CI, and the paired ratios to ``passive`` ``x/p`` and to the
optimum ``lqr`` ``x/o`` (how far a policy is from the optimum: 1 is the optimum, which on the
linear plant nothing can beat). Groups: every
run of a suite (``scenario = "*"``, ``fault_kind = "*"``), per fault kind (suites with several
kinds; ``scenario = "*"``) and per scenario (suites with several scenarios).

Scores (:mod:`.scores`): every run's ``score = 100 × (passive − cost) / (passive − reference)`` on
the same car, 0 = passive and 100 = :data:`SCORE_REFERENCE` (``lqr_fault_aware``, the optimum told
the true faults: privileged, a bound; ``lqr`` on a healthy car); every table has a ``score`` column
and names its reference in its caption. :mod:`.aggregates` aggregates them across the tasks
(suite × scenario at the main period) and training seeds with rliable: interquartile mean, mean,
median and optimality gap with stratified bootstrap 95 % intervals, performance profiles and the
probability of improvement of each agent over ``lqg``; runs named ``<name>-s<seed>`` (e.g.
``--agents all,runs/ppo-x-s1,runs/ppo-x-s2``) join the shipped ``<name>``'s group.

Output (:func:`write`): ``benchmark.csv`` (tidy rows, :data:`CSV_COLUMNS`, SI units),
``runs.csv`` (every run's cost and score with its group and training seed,
:data:`~.aggregates.RUNS_COLUMNS`: to recompute the aggregates), ``aggregates.md``, ``aggregates.csv`` and
``aggregates.png`` (the rliable table and figure; needs rliable, the ``bench`` extra),
``table_<suite>_<P>ms.md`` per period × suite, ``kinds_<suite>_<P>ms.md`` (by fault kind),
``summary.md`` (all of them, with notes: in the quick setting the measured CI half-widths, see
:meth:`BenchmarkResult.quick_note`), and with matplotlib (:mod:`.plots`)
``pareto_<suite>_<P>ms.png`` (body acceleration against the mean tire load of both axles),
``bars_<suite>_<P>ms.png`` (each indicator and the cost / passive, paired), ``psd_body_acc.png``
(the healthy car's body-acceleration PSD with the ISO 2631-1 bands), ``timeseries.png`` (body
acceleration and actuator forces under the paper's fault, onset marked) for passive, lqr,
rbf_fosmc_ftc and the best agent (:mod:`.series`), and ``learning_curves.png`` (agents whose
folder has ``evaluations.npz``, with passive's and lqr's returns on the same cars).

``body_acc_wk`` is the Wk RMS of the body acceleration sampled once per control period
(:data:`halfcar_gym.evaluate.WK_CONTROL_RATE_NOTE`).

Modules: :mod:`.entries` (the policies: :class:`Entry`, baseline and agent entries, env ids),
:mod:`.suites` (suites as run, the quick setting, fault kinds), :mod:`.grids` (the constant-gain
and skyhook grids), :mod:`.runner` (tasks, :func:`run`), :mod:`.stats` (CIs, paired ratios, tidy
rows), :mod:`.scores` (the normalised score), :mod:`.aggregates` (rliable's statistics),
:mod:`.report` (:class:`BenchmarkResult`, tables, CSV, :func:`write`), :mod:`.series`
(the figures' extra runs), :mod:`.plots` (figures). Every public name is importable from
``halfcar_gym.benchmark``.
"""

from __future__ import annotations

from .aggregates import RUNS_COLUMNS, Aggregates, aggregate, write_runs_csv
from .entries import (
    CONST_SCHEDULES,
    DEFAULT_POLICIES,
    FORCE_POLICIES,
    GAIN_POLICIES,
    OPTIMUM,
    PASSIVE,
    PRIVILEGED,
    REFERENCE,
    Entry,
    agent_entries,
    baseline_entries,
    env_id_of,
)
from .grids import TUNING_DURATION, TUNING_SEEDS, const_gain_choice, skyhook_grid
from .plots import write_plots
from .report import BenchmarkResult, write
from .runner import SCENARIOS_PER_TASK, run
from .scores import MIN_GAIN, SCORE, SCORE_REFERENCE, add_scores, score
from .stats import CSV_COLUMNS, METRICS
from .suites import (
    DEFAULT_PERIODS,
    DEFAULT_SUITES,
    QUICK_DURATION,
    QUICK_SEEDS,
    SuiteRun,
    fault_kind,
    quick_scenarios,
)

__all__ = [
    "CSV_COLUMNS",
    "DEFAULT_PERIODS",
    "DEFAULT_POLICIES",
    "DEFAULT_SUITES",
    "FORCE_POLICIES",
    "GAIN_POLICIES",
    "CONST_SCHEDULES",
    "METRICS",
    "MIN_GAIN",
    "OPTIMUM",
    "PASSIVE",
    "PRIVILEGED",
    "QUICK_DURATION",
    "QUICK_SEEDS",
    "REFERENCE",
    "RUNS_COLUMNS",
    "SCORE",
    "SCORE_REFERENCE",
    "SCENARIOS_PER_TASK",
    "TUNING_DURATION",
    "TUNING_SEEDS",
    "Aggregates",
    "BenchmarkResult",
    "Entry",
    "SuiteRun",
    "add_scores",
    "agent_entries",
    "aggregate",
    "baseline_entries",
    "const_gain_choice",
    "env_id_of",
    "fault_kind",
    "quick_scenarios",
    "run",
    "score",
    "skyhook_grid",
    "write",
    "write_runs_csv",
    "write_plots",
]
