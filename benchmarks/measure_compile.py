"""Where the first run's compilation goes: a short table_press in a process with an empty kernel
cache, its Numba compile events recorded (numba.core.event).

Prints the process's wall time, the whole run's, the time inside Numba's compiles (the
outermost ``numba:compile`` events), the part of it holding LLVM's lock (LLVM's optimisation
passes and code generation, ``numba:llvm_lock``; the rest is Numba's typing and lowering), the
number of functions compiled, and the functions whose own compile (their callees' excluded)
takes longest. The same run again with the cache filled gives the second run's time.

    python benchmarks/measure_compile.py [--top N] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

SHORT = ["duration=0.3", "metrics.free_window=[0.0, 0.1]", "metrics.contact_window=[0.1, 0.3]"]


def _child(top: int) -> None:
    """In the measured process: run the short scenario, recording Numba's events."""
    from numba.core import event

    start = time.perf_counter()
    from unified_ic.scenarios import load_scenario, run_scenario

    with (
        event.install_recorder("numba:compile") as compiles,
        event.install_recorder("numba:llvm_lock") as llvm,
    ):
        run_scenario(load_scenario("table_press", SHORT))
    run = time.perf_counter() - start
    own: dict[str, float] = {}
    stack: list[list] = []  # [name, start, time in callees]
    outermost = 0.0
    for stamp, item in compiles.buffer:
        if item.is_start:
            dispatcher = item.data.get("dispatcher")
            name = dispatcher.py_func.__qualname__ if dispatcher is not None else "?"
            stack.append([name, stamp, 0.0])
            continue
        name, begun, inner = stack.pop()
        duration = stamp - begun
        own[name] = own.get(name, 0.0) + duration - inner
        if stack:
            stack[-1][2] += duration
        else:
            outermost += duration
    starts = [stamp for stamp, item in llvm.buffer if item.is_start]
    ends = [stamp for stamp, item in llvm.buffer if not item.is_start]
    longest = sorted(own.items(), key=lambda pair: -pair[1])[:top]
    print(json.dumps({
        "run_s": run, "compile_s": outermost,
        "llvm_lock_s": sum(e - s for s, e in zip(starts, ends, strict=True)),
        "functions_compiled": len(own), "longest_own_s": longest,
    }))  # fmt: skip


def _measure(cache: str, top: int) -> dict[str, object]:
    environment = dict(os.environ, UNIFIED_IC_CACHE=cache)
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, __file__, "--child", "--top", str(top)],
        env=environment, capture_output=True, text=True, check=True,
    )  # fmt: skip
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["process_s"] = time.perf_counter() - start
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=8)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        _child(args.top)
        return
    with tempfile.TemporaryDirectory(prefix="unified_ic_compile_") as cache:
        cold = _measure(cache, args.top)
        warm = _measure(cache, args.top)
    if args.json:
        print(json.dumps({"cold": cold, "warm": warm}, indent=2))
        return
    compile_s, llvm = cold["compile_s"], cold["llvm_lock_s"]
    print(f"empty cache: process {cold['process_s']:.1f} s, run {cold['run_s']:.1f} s, "
          f"compiling {compile_s:.1f} s ({cold['functions_compiled']} functions): LLVM "
          f"{llvm:.1f} s, Numba's typing and lowering {compile_s - llvm:.1f} s")  # fmt: skip
    print(f"filled cache: process {warm['process_s']:.1f} s, run {warm['run_s']:.1f} s, "
          f"compiling {warm['compile_s']:.2f} s; first / second process of this 0.3 s run "
          f"{cold['process_s'] / warm['process_s']:.2f}")  # fmt: skip
    print("longest own compiles: " + ", ".join(
        f"{name} {seconds:.2f} s" for name, seconds in cold["longest_own_s"]))  # fmt: skip


if __name__ == "__main__":
    main()
