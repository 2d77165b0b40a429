#!/usr/bin/env bash
# Day one from the wheel: installs dist/halfcar_gym-*.whl with its rl, bench, video, zoo, mpc and datasets extras into
# a clean venv outside the checkout and, in an empty folder, does what the README and examples/
# tell a new user: the README's Python blocks, halfcar-gym train (a few thousand steps), loading
# the run, benchmarking it against the references, RL Zoo training on the shipped hyper-parameters
# and benchmarking its run, and the examples that train, benchmark, drive
# your own controller and record a video (HALFCAR_GYM_SMOKE=1: their tiny setting).
#
#   bash tests/wheel_smoke.sh [DIST_DIR=dist]        (make wheel-smoke; part of make test)
#
# The venv holds only the wheel and what pip resolves for it. It is kept between runs in
# ${HALFCAR_WHEEL_SMOKE_CACHE:-~/.cache/halfcar-gym-wheel-smoke}, keyed by the wheel's declared
# dependencies and the Python version, and the wheel is reinstalled into it each run (a fresh
# machine builds it once: torch's wheels make that the slow part). WHEEL_SMOKE_FRESH=1: a new venv.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
dist=$(cd "${1:-$repo/dist}" && pwd)
shopt -s nullglob
wheels=("$dist"/halfcar_gym-*-abi3-*.whl)
if [ ${#wheels[@]} -ne 1 ]; then
  echo "wheel-smoke: expected one abi3 wheel in $dist (make wheel), found ${#wheels[@]}" >&2
  exit 1
fi
wheel=${wheels[0]}
python=${PYTHON:-python3}
t0=$SECONDS
passed=0

step() {  # name command...: runs, counts, stops on the first failure with its output
  local name=$1; shift
  local log="$work/logs/step$((passed + 1)).log" t=$SECONDS
  if "$@" > "$log" 2>&1; then
    passed=$((passed + 1))
    echo "wheel-smoke: ok   $name ($((SECONDS - t)) s)"
  else
    echo "wheel-smoke: FAIL $name; its output:" >&2
    tail -n 40 "$log" >&2
    echo "wheel-smoke: $passed passed, 1 failed" >&2
    exit 1
  fi
}

# The venv: keyed by the wheel's Requires-Dist lines and the interpreter.
key=$("$python" - "$wheel" <<'EOF'
import hashlib, sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z:
    meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
    reqs = sorted(l for l in z.read(meta).decode().splitlines() if l.startswith("Requires-Dist"))
print(hashlib.sha256("\n".join(reqs + [sys.version]).encode()).hexdigest()[:16])
EOF
)
cache=${HALFCAR_WHEEL_SMOKE_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/halfcar-gym-wheel-smoke}
venv="$cache/venv-$key"
case "$venv" in "$repo"/*) echo "wheel-smoke: the venv must be outside the checkout" >&2; exit 1;; esac
extras=rl,bench,video,zoo,mpc,datasets
if [ "${WHEEL_SMOKE_FRESH:-0}" = 1 ] || [ ! -x "$venv/bin/python" ]; then
  rm -rf "$venv"
  mkdir -p "$cache"
  echo "wheel-smoke: new venv $venv"
  "$python" -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  for old in "$cache"/venv-*; do  # venvs of other dependency sets: gigabytes each
    [ "$old" = "$venv" ] || rm -rf "$old"
  done
fi
if [ ! -f "$venv/.complete-$extras" ]; then  # a first or interrupted install, or new extras
  echo "wheel-smoke: pip install $(basename "$wheel")[$extras]"
  "$venv/bin/python" -m pip install --quiet "$wheel[$extras]"
  touch "$venv/.complete-$extras"
else
  echo "wheel-smoke: reusing $venv; reinstalling $(basename "$wheel")"
  "$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps "$wheel"
fi
"$venv/bin/python" -m pip check || { echo "wheel-smoke: pip check failed in $venv" >&2; exit 1; }
echo "wheel-smoke: venv ready in $((SECONDS - t0)) s"

work=$(mktemp -d "${TMPDIR:-/tmp}/halfcar-wheel-smoke.XXXXXX")
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/logs" "$work/user"
cd "$work/user"
export PATH="$venv/bin:$PATH" HALFCAR_GYM_SMOKE=1 OMP_NUM_THREADS=1 MPLBACKEND=Agg
py="$venv/bin/python"

step "installed package, not the checkout" "$py" -c "
import halfcar_gym, pathlib, sys
f = pathlib.Path(halfcar_gym.__file__).resolve()
assert '$venv' in str(f) and '$repo' not in str(f), f
import halfcar_gym._core
print(f)"
version=$("$py" -c "import halfcar_gym; print(halfcar_gym.__version__)")
step "halfcar-gym --version" bash -c "halfcar-gym --version | grep -qx 'halfcar-gym $version'"
step "halfcar-gym hyperparams (package data for RL Zoo)" bash -c '
  f=$(halfcar-gym hyperparams --algo ppo) && test -f "$f" && case "$f" in '"$venv"'/*) ;; *) exit 1;; esac
  grep -q "halfcar_gym/HalfCarBench-v0:" "$f"'

# The README's Python blocks, in order in one session, as a user pastes them.
"$py" - "$repo/README.md" "$work/readme.py" <<'EOF'
import pathlib, re, sys
blocks = re.findall(r"```python\n(.*?)```", pathlib.Path(sys.argv[1]).read_text(), re.S)
assert blocks, "no Python blocks in the README"
pathlib.Path(sys.argv[2]).write_text("\n".join(blocks))
EOF
step "the README's Python code" "$py" "$work/readme.py"

# The README's training and benchmark commands, tiny.
step "halfcar-gym train (8192 steps)" halfcar-gym train --algo ppo --timesteps 8192 --seed 0 --out runs/mine --no-progress
step "halfcar-gym train --preset fast (its YAML is package data)" bash -c '
  halfcar-gym train --preset fast --timesteps 25600 --seed 0 --out runs/fast --no-progress > fast.txt &&
  grep -q "ars_fast.yml" runs/fast/meta.json && grep -q "\"n_envs\": 128" runs/fast/meta.json'
step "agents.load(run) and predict" "$py" -c "
import gymnasium as gym, halfcar_gym as hg, numpy as np
agent = hg.agents.load('runs/mine')
env = gym.make_vec(agent.env_id, num_envs=4, vectorization_mode='vector_entry_point', **agent.env_kwargs)
obs, _ = env.reset(seed=0)
a, _ = agent.predict(obs)
assert a.shape == (4, 2) and np.isfinite(a).all()
print(agent)"
step "halfcar-gym benchmark --agents ppo-force-healthy,runs/mine,runs/fast" bash -c '
  halfcar-gym benchmark --quick --suite random-faults --periods 0.01 --policies passive,lqr,rbf_fosmc_ftc \
      --agents ppo-force-healthy,runs/mine,runs/fast --no-progress --out bench > bench.txt
  grep -q "| mine |" bench.txt && grep -q "| fast |" bench.txt && grep -q "| ppo-force-healthy |" bench.txt &&
  test -f bench/benchmark.csv'

# The rough-road tier with the nonlinear MPC (the mpc extra) and its shipped agent, tiny.
step "halfcar-gym benchmark --suite rough-roads --policies ...,nmpc" bash -c '
  halfcar-gym benchmark --quick --suite rough-roads --periods 0.01 --policies passive,lqr,nmpc --seeds 1 \
      --duration 0.3 --agents bc-nmpc-residual-lqr-rough --no-progress --no-figures --out rough > rough.txt
  grep -q "| nmpc |" rough.txt && grep -q "| bc-nmpc-residual-lqr-rough |" rough.txt &&
  grep -q "E 100 km/h" rough/summary.md'

# The README's RL Zoo commands: RL Zoo trains with the shipped hyper-parameters (a few thousand
# steps) and its run folder loads and benchmarks like ours.
step "python -m rl_zoo3.train -conf \$(halfcar-gym hyperparams --algo ppo)" \
  "$py" -m rl_zoo3.train --algo ppo --env halfcar_gym/HalfCarBench-v0 --gym-packages halfcar_gym \
  -conf "$(halfcar-gym hyperparams --algo ppo)" --env-kwargs observe:"'state'" -n 8192 -f logs --seed 0
step "halfcar-gym benchmark --agents all,<RL Zoo run>" bash -c '
  halfcar-gym benchmark --quick --suite random-faults --periods 0.01 --policies passive,lqr,rbf_fosmc_ftc \
      --agents all,logs/ppo/halfcar_gym-HalfCarBench-v0_1 --no-progress --out zoo-bench > zoo-bench.txt
  grep -q "| ppo/halfcar_gym-HalfCarBench-v0_1 |" zoo-bench.txt && grep -q "| ppo-force-road-curriculum |" zoo-bench.txt'

# The examples a user copies (those without Ray), in their smoke setting.
for ex in train_and_benchmark own_controller record_video bc_from_dataset; do
  step "examples/$ex.py" "$py" "$repo/examples/$ex.py"
done
step "the video was written" bash -c 'ls videos/*.mp4 && test -s "$(ls videos/*.mp4 | head -1)"'

echo "wheel-smoke: $(basename "$wheel") from a clean venv: $passed passed, 0 failed in $((SECONDS - t0)) s"
