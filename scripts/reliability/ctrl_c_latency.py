"""Ctrl-C latency of long Rust calls: each case runs in a subprocess, SIGINT is sent after
``--after`` seconds, and the time until the subprocess catches ``KeyboardInterrupt`` is measured.

Cases: ``simulate`` of 10⁹ s (passive, lqr, rbf_fosmc_ftc every 1 ms and every 10 ms, a Python
callable) and one vector step of 2¹⁹ cars on one thread (about 1.5 s of work in one call, so the
signal lands inside the step; the env is then closed, as the message says).

    .venv/bin/python scripts/reliability/ctrl_c_latency.py [--repeat 3] [--vector-cars 524288]
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import textwrap
import time

CASES = {
    "simulate passive": 'hg.simulate("passive", duration=1e9, record=False)',
    "simulate lqr": 'hg.simulate("lqr", duration=1e9, record=False)',
    "simulate rbf_fosmc_ftc (1 ms)": 'hg.simulate("rbf_fosmc_ftc", duration=1e9, record=False)',
    "simulate rbf_fosmc_ftc (10 ms)": (
        'hg.simulate("rbf_fosmc_ftc", duration=1e9, record=False, control_period=0.01)'
    ),
    "simulate callable": "hg.simulate(lambda x: (0.0, 0.0), duration=1e9, record=False)",
}

VECTOR = """
from halfcar_gym import _core
core = _core.VecCore({n}, num_threads=1)
core.reset(0)
a = np.zeros(({n}, 2))
core.step(a)
print("ready", flush=True)
try:
    while True:
        core.step(a)
except KeyboardInterrupt:
    print("interrupted", time.monotonic(), flush=True)
    try:
        core.step(a)
    except RuntimeError as e:
        print("closed:", str(e)[:120], file=sys.stderr, flush=True)
    sys.exit(3)
"""


def measure(body: str, after: float, ready_in_body: bool) -> float:
    code = "import sys, time\nimport numpy as np\nimport halfcar_gym as hg\n"
    if ready_in_body:
        code += textwrap.dedent(body)
    else:
        code += textwrap.dedent(
            f"""
            print("ready", flush=True)
            try:
                {body}
            except KeyboardInterrupt:
                print("interrupted", time.monotonic(), flush=True)
                sys.exit(3)
            """
        )
    with subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as proc:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(after)
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        line = proc.stdout.readline().split()
        _, err = proc.communicate(timeout=60)
        if proc.returncode != 3 or not line or line[0] != "interrupted":
            raise RuntimeError(f"no KeyboardInterrupt (rc {proc.returncode}): {err[-500:]}")
        if err.strip():
            print("   ", err.strip().splitlines()[-1])
        return float(line[1]) - sent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--after", type=float, default=1.3, help="s between the start and SIGINT")
    ap.add_argument("--vector-cars", type=int, default=1 << 19)
    args = ap.parse_args(argv)
    worst = 0.0
    cases = [(name, body, False) for name, body in CASES.items()]
    cases.append((f"vector step of {args.vector_cars} cars", VECTOR.format(n=args.vector_cars), True))
    for name, body, ready in cases:
        lat = [measure(body, args.after, ready) for _ in range(args.repeat)]
        worst = max(worst, *lat)
        print(
            f"{name:>36}: KeyboardInterrupt after {', '.join(f'{x * 1e3:.0f}' for x in lat)} ms", flush=True
        )
    print(f"worst: {worst * 1e3:.0f} ms")
    return 0 if worst < 1.0 else 1


if __name__ == "__main__":
    sys.exit(main())
