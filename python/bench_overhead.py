#!/usr/bin/env python3
"""The Python module's overhead against the dvrx command (docs/python.md, "Overhead").

    PYTHONPATH=build/python python3 python/bench_overhead.py [--build build] [--algo ALGO]
        [--scene scenes/blobs.json] [--runs 5] [--threads 0] [--rounds 1]

Both sides render the same scene with the same algorithm, after a warm-up render:
  - the CLI: `dvrx render SCENE --repeat N --json` (its own warm-up, then N timed renders in one
    process); `seconds` is the median of RenderResult::seconds;
  - Python: one warm-up dvrx.render, then N timed ones: the median of Render.seconds (the same
    RenderResult::seconds) and the median of the whole dvrx.render(...) call as Python sees it
    (argument parsing, the worker thread and GIL release, the reproduction attributes, the
    result object).
The overhead is (Python − CLI) / CLI on the medians; the issue's bound is 2 %. --rounds repeats
the whole comparison, alternating which side goes first, to show the machine's noise.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def cli_medians(cli: pathlib.Path, scene: str, algo: str, runs: int, threads: int):
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "bench.exr"
        t0 = time.perf_counter()
        p = subprocess.run(
            [str(cli), "render", scene, "--algo", algo, "--repeat", str(runs), "--threads",
             str(threads), "--json", "--no-png", "-o", str(out)],
            capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
    j = json.loads(p.stdout)
    return float(j["seconds"]), [float(x) for x in j["timed_runs"]], wall


def python_medians(dvrx, scene_path: str, algo: str, runs: int, threads: int):
    scene = dvrx.Scene.load(scene_path)
    dvrx.render(scene, algo, threads=threads)  # warm-up
    seconds, calls = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        r = dvrx.render(scene, algo, threads=threads)
        calls.append(time.perf_counter() - t0)
        seconds.append(r.seconds)
    return statistics.median(seconds), statistics.median(calls), seconds, calls


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=str(ROOT / "build"), help="build folder (BUILD/dvrx)")
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "blobs.json"))
    ap.add_argument("--algo", default="ray-face-data")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = ap.parse_args()

    build = pathlib.Path(args.build).resolve()
    sys.path.insert(0, str(build / "python"))
    import dvrx  # noqa: E402  (from the build folder)

    results = []
    for k in range(args.rounds):
        # Alternate which side goes first (ABBA), so that a drift of the machine's load does
        # not always favour the same side.
        if k % 2 == 0:
            cli_s, cli_runs, cli_wall = cli_medians(build / "dvrx", args.scene, args.algo,
                                                    args.runs, args.threads)
        py_s, py_call, py_runs, py_calls = python_medians(dvrx, args.scene, args.algo,
                                                          args.runs, args.threads)
        if k % 2 == 1:
            cli_s, cli_runs, cli_wall = cli_medians(build / "dvrx", args.scene, args.algo,
                                                    args.runs, args.threads)
        row = {
            "round": k + 1, "scene": args.scene, "algo": args.algo, "runs": args.runs,
            "cli_seconds_median": cli_s, "cli_timed_runs": cli_runs,
            "cli_process_wall": cli_wall,
            "python_seconds_median": py_s, "python_call_median": py_call,
            "python_seconds": py_runs, "python_calls": py_calls,
            "overhead_seconds_pct": 100.0 * (py_s - cli_s) / cli_s,
            "overhead_call_pct": 100.0 * (py_call - cli_s) / cli_s,
            "binding_ms": 1000.0 * (py_call - py_s),
        }
        results.append(row)
        if not args.json:
            print(f"round {k + 1}: {args.algo} on {pathlib.Path(args.scene).name}, "
                  f"median of {args.runs} after warm-up")
            print(f"  CLI    render seconds   {cli_s:.4f} s")
            print(f"  Python render seconds   {py_s:.4f} s  ({row['overhead_seconds_pct']:+.2f} %)")
            print(f"  Python whole call       {py_call:.4f} s  ({row['overhead_call_pct']:+.2f} %"
                  f" of the CLI's render; {row['binding_ms']:.2f} ms outside the render)")
    if args.json:
        print(json.dumps(results, indent=2))
    if not args.json and len(results) > 1:
        cli = statistics.median(r["cli_seconds_median"] for r in results)
        py = statistics.median(r["python_seconds_median"] for r in results)
        call = statistics.median(r["python_call_median"] for r in results)
        binding = statistics.median(r["binding_ms"] for r in results)
        print(f"over {len(results)} rounds (medians): CLI {cli:.4f} s, Python render {py:.4f} s "
              f"({100 * (py - cli) / cli:+.2f} %), whole call {call:.4f} s "
              f"({100 * (call - cli) / cli:+.2f} %); outside the render {binding:.2f} ms "
              f"({100 * binding / 1000 / cli:.2f} % of the render)")
    if not args.json:
        print("bound: 2 %; on a loaded machine the rounds' spread shows the noise")
    return 0


if __name__ == "__main__":
    sys.exit(main())
