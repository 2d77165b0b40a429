"""Env-steps/s of the native vector env against a plain-numpy batch of the same plant, Gymnasium's
``SyncVectorEnv`` over single envs and the SB3 adapter, measured in one process, alternating.

One env-step = one car advanced by one control period (10 ms = 10 RK4 plant steps of 1 ms, ISO
8608 class B road at 60 km/h). Variants (one thread unless named ``2thr``):

* ``force``, ``gain``: ``make_vec(N).step`` in force / gain mode (the FOSMC law runs per period);
* ``force 2thr``: force mode on two threads;
* ``ctrl:<name>``: a reference controller in the loop (``ReferencePolicy(env, name).predict`` then
  ``step``; ``rbf_gain`` is the RBF gain scheduler in gain mode);
* ``core``: ``VecCore.step`` alone (the Rust batch and the output copies, no Python wrapper);
* ``numpy``: the same plant (RK4, cubic springs, signed quadratic dampers, tire damping, OU road
  with the rear delay line) as a numpy batch written here, no metrics or reward;
* ``sync``: ``gymnasium.vector.SyncVectorEnv`` over N single envs (N <= 256);
* ``sb3``: ``halfcar_gym.sb3.to_sb3(make_vec(N))``, ``step_async`` + ``step_wait``.

Run: ``.venv/bin/python benches/throughput.py [--seconds 0.5] [--rounds 3] [--sizes 1 16 256 4096]
[--clock cpu] [--stat best] [--only force,gain] [--plot docs/throughput.png] [--write docs/performance.md]``.
Each figure is the median (``--stat best``: the best) of the rounds; rounds alternate over all
variants so that drifts of the machine hit them alike. To compare two builds, run the command
with each (``PYTHONPATH`` pointing at the other checkout's ``envs``), alternating.
``--clock cpu`` times the process's CPU time (every thread) instead of the wall clock: on a machine
shared with other jobs it leaves out the time the process waited for a core (the ``2thr`` variant
then reports env-steps per CPU-second of both threads, not per second).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

import halfcar_gym as hg

ENV_ID = "halfcar_gym/HalfCar-v0"
CONTROLLERS = ("smc", "fosmc", "rbf_fosmc", "rbf_fosmc_ftc", "lqr")


def make(n: int, threads: int = 1, **kw) -> gym.vector.VectorEnv:
    env = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", num_threads=threads, **kw)
    env.reset(seed=0)
    return env


def actions(n: int) -> np.ndarray:
    return np.random.default_rng(0).uniform(-0.3, 0.3, size=(n, 2)).astype(np.float32)


class NumpyBatch:
    """The plant of ``halfcar::model::plant`` over N cars in numpy: RK4 with cubic springs, signed
    quadratic dampers, tire stiffness and damping, the ISO 8608 road as an exactly sampled OU
    process with the rear wheel on a delay line of the front. No metrics, reward or faults."""

    def __init__(self, n: int, dt: float = 1e-3, substeps: int = 10, seed: int = 0):
        p = hg.default_params()
        self.p, self.n, self.dt, self.substeps = p, n, dt, substeps
        self.x = np.zeros((8, n))
        speed = 60 / 3.6
        a_ou = 2 * np.pi * 0.011 * speed
        q = (2 * np.pi * 0.1) ** 2 * 64e-6 * speed / 2
        self.decay = np.exp(-a_ou * dt)
        self.sigma = np.sqrt(q * (1 - self.decay**2) / (2 * a_ou))
        delay = (p["a"] + p["b"]) / speed / dt
        self.delay_steps, self.delay_frac = int(delay), delay - int(delay)
        self.history = np.zeros((self.delay_steps + 2, n))
        self.step_no = 0
        self.front = np.zeros(n)
        self.rng = np.random.default_rng(seed)

    def road(self) -> tuple[np.ndarray, np.ndarray]:
        self.step_no += 1
        self.front = self.decay * self.front + self.sigma * self.rng.standard_normal(self.n)
        h = self.history
        h[self.step_no % len(h)] = self.front
        newer = h[(self.step_no - self.delay_steps) % len(h)]
        older = h[(self.step_no - self.delay_steps - 1) % len(h)]
        return self.front, newer + self.delay_frac * (older - newer)

    def deriv(self, x: np.ndarray, zg: tuple, vg: tuple, u: np.ndarray) -> np.ndarray:
        p = self.p
        zs, ph, z1, z2, vs, w, v1, v2 = x
        d1, d2 = zs - p["a"] * ph - z1, zs + p["b"] * ph - z2
        r1, r2 = vs - p["a"] * w - v1, vs + p["b"] * w - v2
        f1 = -(p["ks_front"] * d1 + p["ksn_front"] * d1**3) - (
            p["cs_front"] * r1 + p["csn_front"] * r1 * np.abs(r1)
        )
        f2 = -(p["ks_rear"] * d2 + p["ksn_rear"] * d2**3) - (
            p["cs_rear"] * r2 + p["csn_rear"] * r2 * np.abs(r2)
        )
        f1, f2 = f1 + u[0], f2 + u[1]
        t1 = p["kt_front"] * (zg[0] - z1) + p["ct_front"] * (vg[0] - v1)
        t2 = p["kt_rear"] * (zg[1] - z2) + p["ct_rear"] * (vg[1] - v2)
        return np.stack(
            [
                vs,
                w,
                v1,
                v2,
                (f1 + f2) / p["body_mass"],
                (-p["a"] * f1 + p["b"] * f2) / p["pitch_inertia"],
                (-f1 + t1) / p["unsprung_mass_front"],
                (-f2 + t2) / p["unsprung_mass_rear"],
            ]
        )

    def step(self, act: np.ndarray) -> np.ndarray:
        u = np.clip(act.T.astype(np.float64), -1, 1) * self.p["force_limit"]
        dt = self.dt
        for _ in range(self.substeps):
            start = (self.front, self.history[(self.step_no - self.delay_steps) % len(self.history)])
            end = self.road()
            vg = ((end[0] - start[0]) / dt, (end[1] - start[1]) / dt)
            mid = tuple(0.5 * (s + e) for s, e in zip(start, end, strict=True))
            x = self.x
            k1 = self.deriv(x, start, vg, u)
            k2 = self.deriv(x + 0.5 * dt * k1, mid, vg, u)
            k3 = self.deriv(x + 0.5 * dt * k2, mid, vg, u)
            k4 = self.deriv(x + dt * k3, end, vg, u)
            self.x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return self.x


def variants(n: int, cores: int) -> dict[str, Callable[[], None]]:
    """Name -> one call that advances N cars by one control period."""
    a = actions(n)
    out: dict[str, Callable[[], None]] = {}
    force, gain = make(n), make(n, action_mode="gain")
    out["force"] = lambda: force.step(a)
    out["gain"] = lambda: gain.step(a)
    if cores > 1:
        two = make(n, threads=cores)
        out[f"force {cores}thr"] = lambda: two.step(a)
    core = make(n).unwrapped._engine.core
    out["core"] = lambda: core.step(a)
    for name in CONTROLLERS:
        env = make(n)
        policy = hg.ReferencePolicy(env, name)
        obs = [env.reset(seed=0)[0]]

        def run(env=env, policy=policy, obs=obs):
            obs[0] = env.step(policy.predict(obs[0])[0])[0]

        out[f"ctrl:{name}"] = run
    genv = make(n, action_mode="gain")
    gpol = hg.ReferencePolicy(genv, "rbf_fosmc")
    gobs = [genv.reset(seed=0)[0]]

    def run_gain() -> None:
        gobs[0] = genv.step(gpol.predict(gobs[0])[0])[0]

    out["ctrl:rbf_gain"] = run_gain
    nb = NumpyBatch(n)
    out["numpy"] = lambda: nb.step(a)
    if n <= 256:
        sync = gym.vector.SyncVectorEnv([lambda: gym.make(ENV_ID) for _ in range(n)])
        sync.reset(seed=0)
        out["sync"] = lambda: sync.step(a)
    try:
        from halfcar_gym.sb3 import to_sb3
    except ImportError:  # stable-baselines3 not installed
        return out
    sb = to_sb3(make(n))
    sb.reset()

    def sb3_step() -> None:
        sb.step_async(a)
        sb.step_wait()

    out["sb3"] = sb3_step
    return out


def rate(
    fn: Callable[[], None], n: int, seconds: float, clock: Callable[[], float] = time.perf_counter
) -> float:
    """Env-steps per second of ``clock`` (s) over at least ``seconds`` of it."""
    for _ in range(2):
        fn()
    calls, start = 0, clock()
    while True:
        fn()
        calls += 1
        elapsed = clock() - start
        if elapsed >= seconds:
            return calls * n / elapsed


def cpu_model() -> str:
    """The CPU's model name and widest vector extension (Linux: /proc/cpuinfo), else the machine."""
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.processor() or platform.machine()
    model = next((ln.split(":", 1)[1].strip() for ln in info.splitlines() if ln.startswith("model name")), "")
    flags = next((ln.split(":", 1)[1].split() for ln in info.splitlines() if ln.startswith("flags")), [])
    vec = "AVX-512" if "avx512f" in flags else "AVX2, no AVX-512" if "avx2" in flags else "no AVX2"
    return f"{model or platform.machine()} ({vec})"


def fmt(v: float | None) -> str:
    return "–" if v is None else f"{v:,.0f}"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seconds", type=float, default=0.5, help="time per measurement, s")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds (median kept)")
    parser.add_argument(
        "--stat",
        choices=["median", "best"],
        default="median",
        help="keep the median of the rounds, or the best (for A/B runs on a noisy machine)",
    )
    parser.add_argument("--only", default=None, help="comma-separated variants to measure (default all)")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 256, 1024, 4096])
    parser.add_argument(
        "--clock",
        choices=["wall", "cpu"],
        default="wall",
        help="wall clock, or the process's CPU time (all threads) on a shared machine",
    )
    parser.add_argument("--plot", type=Path, default=None, help="write the throughput-vs-N plot here")
    parser.add_argument("--write", type=Path, default=None, help="write the figures into this Markdown file")
    args = parser.parse_args()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    results: dict[int, dict[str, float]] = {}
    for n in args.sizes:
        fns = variants(n, cores)
        if args.only:
            wanted = [v.strip() for v in args.only.split(",") if v.strip()]
            unknown = [v for v in wanted if v not in fns]
            if unknown:
                parser.error(f"--only: unknown variants {unknown}; allowed: {', '.join(fns)}")
            fns = {k: fns[k] for k in wanted}
        samples: dict[str, list[float]] = {k: [] for k in fns}
        for _ in range(args.rounds):
            for name, fn in fns.items():
                samples[name].append(rate(fn, n, args.seconds, clock))
        keep = statistics.median if args.stat == "median" else max
        results[n] = {k: keep(v) for k, v in samples.items()}
        print(f"N={n}: " + ", ".join(f"{k} {v:,.0f}" for k, v in results[n].items()), flush=True)
    names = list(dict.fromkeys(k for r in results.values() for k in r))
    cpu = cpu_model()
    per = "CPU-second" if args.clock == "cpu" else "s"
    load = f", load average {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
    kept = f"{args.stat} of {args.rounds} alternating rounds"
    header = f"# {cpu}, {cores} cores{load}, env-steps/{per} ({kept})"
    lines = [header, "", "| variant | " + " | ".join(f"N = {n}" for n in results) + " |"]
    lines.append("|---|" + "---:|" * len(results))
    for k in names:
        lines.append(f"| {k} | " + " | ".join(fmt(results[n].get(k)) for n in results) + " |")
    lines += [
        "",
        "| ratio | " + " | ".join(f"N = {n}" for n in results) + " |",
        "|---|" + "---:|" * len(results),
    ]

    def ratio(num: str, den: str) -> str:
        cells = []
        for n in results:
            r = results[n]
            cells.append(f"{r[num] / r[den]:.2f}×" if num in r and den in r else "–")
        return " | ".join(cells)

    rows = [("force / numpy", "force", "numpy"), ("gain / force", "gain", "force")]
    rows += [(f"{k} / force", k, "force") for k in names if k.startswith("ctrl:")]
    if cores > 1:
        rows.append((f"{cores} threads / 1", f"force {cores}thr", "force"))
    rows += [("sb3 / force", "sb3", "force"), ("force / sync", "force", "sync")]
    rows.append(("force / core (Python wrapper)", "force", "core"))
    for label, num, den in rows:
        if any(num in r and den in r for r in results.values()):  # rows of measured variants only
            lines.append(f"| {label} | {ratio(num, den)} |")
    table = "\n".join(lines)
    print()
    print(table)
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4.5))
        for k in ["force", "gain", f"force {cores}thr", "ctrl:rbf_fosmc_ftc", "sb3", "sync", "numpy"]:
            xs = [n for n in results if k in results[n]]
            if xs:
                ax.plot(xs, [results[n][k] for n in xs], marker="o", label=k)
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="num_envs N",
            ylabel="env-steps/s",
            title="halfcar_gym throughput",
        )
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")
    if args.write is not None:
        text = args.write.read_text() if args.write.exists() else ""
        begin, end = "<!-- throughput:begin -->", "<!-- throughput:end -->"
        block = f"{begin}\n```\n{table}\n```\n{end}"
        if begin in text and end in text:
            text = text[: text.index(begin)] + block + text[text.index(end) + len(end) :]
        else:
            text = text.rstrip() + "\n\n" + block + "\n"
        args.write.write_text(text)
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
