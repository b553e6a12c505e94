#!/usr/bin/env python3
"""What calling through Python costs (docs/python.md "Speed"):

1. Renderer.render_frame against holo::Renderer::RenderFrame in C++: the demo scene at
   1920 x 1080, 1e4 points, frames 0..7 per repetition, warm. (a) In one process, each frame
   from Python then the same frame straight from C++ on the same renderer; (b) against holo_bench
   BM_ApiRenderFrame in its own process, blocks of C++ and Python repetitions alternating.
2. point_field on 1e5 NumPy points against `holo field` on the same points (a PLY written by
   `holo points`, its green points): the Python call's wall time against the command's own
   compute stages (plan + splat+propagate from --stats; reading the PLY and writing the .npy
   left out).

Medians. Usage: PYTHONPATH=build/release/python python3 bench/python_bench.py [--build build/release]
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np


def cpp_frame_ms(build, repetitions):
    out = subprocess.run([str(build / "holo_bench"), "--benchmark_filter=BM_ApiRenderFrame",
                          f"--benchmark_repetitions={repetitions}", "--benchmark_format=json"],
                         capture_output=True, text=True, check=True).stdout
    runs = [b for b in json.loads(out)["benchmarks"] if b.get("run_type") == "iteration"]
    return [b["real_time"] for b in runs]  # ms per frame (kMillisecond), one per repetition


def python_frame_ms(renderer, repetitions):
    times = []
    for _ in range(repetitions):
        start = time.perf_counter()
        for frame in range(8):
            renderer.render_frame(frame)
        times.append((time.perf_counter() - start) / 8 * 1e3)
    return times


def read_ply(path):
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "python" / "tests"))
    from conftest import read_ply as read
    return read(path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build/release")
    parser.add_argument("--blocks", type=int, default=3, help="alternating C++ / Python blocks")
    parser.add_argument("--repetitions", type=int, default=5, help="repetitions per block")
    parser.add_argument("--field-runs", type=int, default=5)
    parser.add_argument("--skip-frame", action="store_true")
    parser.add_argument("--skip-field", action="store_true")
    args = parser.parse_args()
    build = pathlib.Path(args.build)
    import holo

    if not args.skip_frame:
        renderer = holo.Renderer({"render.points": 10000})
        python_frame_ms(renderer, 1)  # warm: scene, tables, plans, frames 0..7 once
        # (a) In one process, paired frame by frame: render_frame(f) from Python, then the same
        # frame by holo::Renderer::RenderFrame called straight from C++ (holo._time_frames_in_cpp),
        # so that both see the same load.
        py, cpp = [], []
        for _ in range(args.blocks * args.repetitions):
            py_rep, cpp_rep = 0.0, 0.0
            for frame in range(8):
                start = time.perf_counter()
                renderer.render_frame(frame)
                py_rep += time.perf_counter() - start
                cpp_rep += holo._holo._time_frames_in_cpp(renderer, [frame])[0] / 1e3
            py.append(py_rep / 8 * 1e3)
            cpp.append(cpp_rep / 8 * 1e3)
        c, p = statistics.median(cpp), statistics.median(py)
        print(f"frame 1920 x 1080, 1e4 points, paired in one process: C++ {c:.2f} ms, Python {p:.2f} ms "
              f"(medians of {len(cpp)} repetitions of 8 frames): Python costs {100 * (p / c - 1):+.2f} %")
        # (b) Against holo_bench BM_ApiRenderFrame (another process), blocks alternating.
        if (build / "holo_bench").exists():
            cpp, py = [], []
            for _ in range(args.blocks):
                cpp += cpp_frame_ms(build, args.repetitions)
                py += python_frame_ms(renderer, args.repetitions)
            c, p = statistics.median(cpp), statistics.median(py)
            print(f"frame 1920 x 1080, 1e4 points, against holo_bench: C++ {c:.2f} ms, Python {p:.2f} ms (medians of "
                  f"{len(cpp)} repetitions of 8 frames): Python costs {100 * (p / c - 1):+.2f} %")

    if not args.skip_field:
        with tempfile.TemporaryDirectory() as tmp:
            ply = pathlib.Path(tmp) / "points.ply"
            subprocess.run([str(build / "holo"), "points", "--points", "300000", "--out", str(ply)], check=True,
                           capture_output=True)
            p = read_ply(ply)
            green = np.flatnonzero(p["channel"] == 1)[:100000]
            cols = {k: p[k][green] for k in ("x", "y", "z", "amplitude", "phase")}
            subset = pathlib.Path(tmp) / "green.ply"
            write_green_ply(subset, cols)
            cli, py = [], []
            config = holo.Config({})
            holo.point_field(**cols, channel="g", config=config)  # warm: transfer functions, plans
            for _ in range(args.field_runs):
                stats = subprocess.run([str(build / "holo"), "field", "--points", str(subset), "--channel", "g",
                                        "--stats", "--out", str(pathlib.Path(tmp) / "f.npy")],
                                       capture_output=True, text=True, check=True).stderr
                ms = {line.split()[0]: float(line.split()[1]) for line in stats.splitlines()
                      if len(line.split()) == 2 and line.split()[0] in ("plan", "splat+propagate")}
                cli.append(ms["plan"] + ms["splat+propagate"])
                start = time.perf_counter()
                holo.point_field(**cols, channel="g", config=config)
                py.append((time.perf_counter() - start) * 1e3)
            c, q = statistics.median(cli), statistics.median(py)
            print(f"point_field {len(green)} points 1920 x 1080: holo field {c:.1f} ms, Python {q:.1f} ms "
                  f"(medians of {len(cli)}): Python costs {100 * (q / c - 1):+.2f} %")


def write_green_ply(path, cols):
    n = len(cols["x"])
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty double x\nproperty double y\n"
              "property double z\nproperty float amplitude\nproperty float phase\nproperty uchar channel\nend_header\n")
    table = np.zeros(n, dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("amplitude", "<f4"), ("phase", "<f4"),
                               ("channel", "u1")])
    for k, v in cols.items():
        table[k] = v
    table["channel"] = 1
    path.write_bytes(header.encode() + table.tobytes())


if __name__ == "__main__":
    main()
