#!/usr/bin/env bash
# Trains every agent docs/results.md reports (the shipped zoo, the extra training seeds and the
# agents that left the zoo), two runs at a time on a 2-core machine, then copies the seed-0 runs of
# the zoo into the package (agents/ship.py).
# Seed 0 ships whatever it scores: no selection among seeds. Usage: bash agents/train_shipped.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
HG=.venv/bin/halfcar-gym
mkdir -p runs
run() {  # name seed args...
  local name=$1 seed=$2; shift 2
  $HG train "$@" --seed "$seed" --out "runs/$name-s$seed" --no-progress > "runs/$name-s$seed.log" 2>&1
  tail -1 "runs/$name-s$seed.log"
}
run ppo-force-healthy 0 --algo ppo --action-mode force & run ppo-force-curriculum 0 --algo ppo --action-mode force --faults curriculum & wait
run ppo-gain-healthy 0 --algo ppo --action-mode gain & run ppo-gain-curriculum 0 --algo ppo --action-mode gain --faults curriculum & wait
# The richer gain action set: the switching gains and the damper weight per corner (docs/results.md, "Gain scheduling").
GD=(--algo ppo --action-mode gain --gain-schedule gains_damper --timesteps 3000000)
run ppo-gain-damper-healthy 0 "${GD[@]}" & run ppo-gain-damper-curriculum 0 "${GD[@]}" --faults curriculum & wait
run ppo-gain-damper-curriculum 1 "${GD[@]}" --faults curriculum & run ppo-gain-damper-curriculum 2 "${GD[@]}" --faults curriculum & wait
# A learned residual on the damper weights that track lqr (fosmc_lqr_damper, privileged; docs/results.md,
# "Gain scheduling": the base does what the learned schedulers alone did not).
run ppo-gain-damper-tracker-curriculum 0 "${GD[@]}" --residual-on fosmc_lqr_damper --faults curriculum &
run ppo-gain-damper-tracker-fault-aware-curriculum 0 "${GD[@]}" --residual-on fosmc_lqr_fault_aware_damper \
    --faults curriculum & wait
run ppo-force-curriculum-no-stuck 0 --algo ppo --action-mode force --faults curriculum --exclude-kinds stuck &
run ppo-residual-lqr-curriculum 0 --algo ppo --action-mode force --faults curriculum --residual-on lqr_independent_road & wait
FS=(--algo ppo --action-mode force --faults curriculum --no-observe-fault)  # force sensors, no privileged fault state
run ppo-force-curriculum-forcesensor 0 "${FS[@]}" & run ppo-force-healthy 1 --algo ppo --action-mode force & wait
run ppo-force-curriculum 1 --algo ppo --action-mode force --faults curriculum & run ppo-force-curriculum-forcesensor 1 "${FS[@]}" & wait
run ppo-force-healthy 2 --algo ppo --action-mode force & run ppo-force-curriculum 2 --algo ppo --action-mode force --faults curriculum & wait
run ppo-force-curriculum-forcesensor 2 "${FS[@]}" & run ppo-force-sensors-curriculum 0 "${FS[@]}" --observe sensors & wait
run ppo-force-sensors-curriculum 1 "${FS[@]}" --observe sensors & run ppo-force-sensors-curriculum 2 "${FS[@]}" --observe sensors & wait
# Memory and an action scale where the useful forces are (docs/results.md, "Agents against the optimum"):
# the front road over the wheelbase delay (privileged, what lqr knows), or the last 15 observations.
RD=(--road-history 8 --action-scale 0.25)
run ppo-force-road-healthy 0 --algo ppo --action-mode force "${RD[@]}" &
run ppo-force-sensors-history-healthy 0 --algo ppo --action-mode force --observe sensors --history 15 --action-scale 0.25 & wait
run sac-force-road-healthy 0 --algo sac --action-mode force --road-history 8 --timesteps 200000 &
run ppo-force-road-curriculum 0 --algo ppo --action-mode force --faults curriculum --no-observe-fault "${RD[@]}" &
run ppo-force-residual-lqg-curriculum 0 --algo ppo --action-mode force --faults curriculum --observe sensors --no-observe-fault --residual-on lqg & wait
run ppo-lstm-force-sensors-healthy 0 --algo ppo_lstm --action-mode force --observe sensors --action-scale 0.25 & wait
# A linear actor (the optimum's own form: linear in the state and the road history), 32 road points
# or the last 15 sensor frames (docs/results.md, "A linear actor").
LIN=(--params "policy_kwargs:dict(log_std_init=-2, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[], vf=[64, 64]))")
for seed in 0 1 2 3 4; do
  run ppo-force-road-linear-healthy "$seed" --algo ppo --action-mode force --road-history 32 --action-scale 0.25 "${LIN[@]}" &
  run ppo-force-sensors-history-linear-healthy "$seed" --algo ppo --action-mode force --observe sensors --history 15 \
      --action-scale 0.25 "${LIN[@]}" & wait
done
# SAC with a linear actor on the same observation (docs/results.md, "SAC with a linear actor"):
# discount 0.95 (a 0.2 s horizon, longer than the 0.144 s wheelbase delay), target
# entropy -4 (~25 N of exploration at 0.25 action scale), 64-64 critics; 150 k steps, a twentieth of PPO's.
SL=(--params gamma:0.95 target_entropy:-4.0 "policy_kwargs:dict(log_std_init=-3, net_arch=dict(pi=[], qf=[64, 64]))")
SR=(--algo sac --action-mode force --road-history 32 --timesteps 150000)
run sac-force-road-linear-healthy 0 "${SR[@]}" "${SL[@]}" & run sac-force-road-linear-healthy 1 "${SR[@]}" "${SL[@]}" & wait
run sac-force-road-linear-healthy 2 "${SR[@]}" "${SL[@]}" & wait
RL=(--algo ppo --action-mode force --faults curriculum --observe sensors --no-observe-fault --residual-on lqg)
for seed in 1 2; do  # extra training seeds of the two best memory agents (docs/results.md)
  run ppo-force-road-healthy "$seed" --algo ppo --action-mode force "${RD[@]}" &
  run ppo-force-residual-lqg-curriculum "$seed" "${RL[@]}" & wait
done
# Fault tolerance from the sensors (docs/results.md, "Fault tolerance from the sensors"): the
# reference detector's alarm and estimates observed (computed from the sensors, not privileged),
# the delivered forces and the 8 previous frames; five training seeds (the aggregate scores).
FT=(--algo ppo --action-mode force --faults curriculum --observe sensors --no-observe-fault --history 8 --action-scale 0.25)
run ppo-force-sensors-fdi-curriculum 0 "${FT[@]}" --observe-diagnosis &
run ppo-force-sensors-fdi-curriculum 1 "${FT[@]}" --observe-diagnosis & wait
run ppo-force-sensors-fdi-curriculum 2 "${FT[@]}" --observe-diagnosis &
run ppo-force-sensors-fdi-curriculum 3 "${FT[@]}" --observe-diagnosis & wait
run ppo-force-sensors-fdi-curriculum 4 "${FT[@]}" --observe-diagnosis
# The rough-road tier (docs/results.md, "The rough-road tier"): PPO residuals on lqr (lqr's
# information) and on lqg (the sensors) on the tier's roads, two seeds each, which learn nothing
# (reported); then the shipped agents: the same networks fitted to the nonlinear MPC's residual
# (behaviour cloning, agents/imitate_mpc.py; the PPO run of the same seed is the template).
RR=(--algo ppo --action-mode force --roads rough --timesteps 3000000)
for seed in 0 1; do
  run ppo-force-residual-lqr-rough "$seed" "${RR[@]}" --residual-on lqr --road-history 32 &
  run ppo-force-residual-lqg-rough "$seed" "${RR[@]}" --observe sensors --residual-on lqg & wait
done
IM=(.venv/bin/python agents/imitate_mpc.py)
mkdir -p runs/bc-data
for kind in lqr lqg; do
  for seed in 0 1; do
    for part in $((2 * seed)) $((2 * seed + 1)); do
      "${IM[@]}" collect --template "runs/ppo-force-residual-$kind-rough-s$seed" --residual-scale 1.0 \
        --cars 8 --steps 6000 --part "$part" --out "runs/bc-data/$kind-part$part.npz" &
    done
    wait
    "${IM[@]}" fit --template "runs/ppo-force-residual-$kind-rough-s$seed" --seed "$seed" \
      --data "runs/bc-data/$kind-part$((2 * seed)).npz,runs/bc-data/$kind-part$((2 * seed + 1)).npz" \
      --out "runs/bc-nmpc-residual-$kind-rough-s$seed"
  done
done
# SAC's curve plateaus with ±0.01 of noise: it ships the evaluation callback's best model (RL Zoo's
# --load-best, chosen on the evaluation cars), PPO's best is its last (docs/results.md).
# The curated zoo (halfcar_gym/agents/roles.py): the 12 agents that ship; the other runs above stay
# in runs/ (docs/results.md reports them).
.venv/bin/python agents/ship.py runs/sac-force-road-linear-healthy-s0 sac-force-road-linear-healthy --best
for name in ppo-force-healthy ppo-force-road-linear-healthy ppo-force-sensors-history-linear-healthy \
            ppo-force-road-curriculum ppo-force-residual-lqg-curriculum ppo-force-sensors-fdi-curriculum \
            ppo-lstm-force-sensors-healthy ppo-gain-healthy ppo-gain-damper-tracker-fault-aware-curriculum \
            bc-nmpc-residual-lqr-rough bc-nmpc-residual-lqg-rough; do
  .venv/bin/python agents/ship.py "runs/$name-s0" "$name"
done
