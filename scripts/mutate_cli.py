#!/usr/bin/env python3
"""Mutation run of the holo executable, as a hostile user would: seeded mutations of every
input format the executable reads, each run under a time limit and tallied by exit status (0,
2, anything else). PLY, OBJ and glTF scenes, TOML configs and --set overrides go through
`holo points`; hologram point files through `holo field --points`; a render folder's phase map
(PNG), channel_power.json and holo.toml, and a LUT file, through `holo reconstruct`. The
contract (DESIGN.md) allows only 0 and 2, and no output file after 2; every other outcome is
listed with the input that caused it.

    scripts/mutate_cli.py build/release/holo [--cases 100] [--seed 1] [--keep DIR]
"""
import argparse
import os
import random
import shutil
import subprocess
import sys
import tempfile

SMALL = ["--set", "slm.width=96", "--set", "slm.height=64", "--set", "hologram.wrp_distance=0.002",
         "--set", "hologram.d_max=0.002", "--points", "200"]

PLY = (b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
       b"element face 2\nproperty list uchar int vertex_indices\nend_header\n"
       b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n")
OBJ = b"o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n"
GLTF = (b'{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],'
        b'"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],'
        b'"buffers":[{"byteLength":60,"uri":"data:application/octet-stream;base64,'
        b'AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAgD8AAAAAAAAAAAAAgD8AAAAAAAABAAIAAAACAAMA"}],'
        b'"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":12}],'
        b'"accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},'
        b'{"bufferView":1,"componentType":5123,"count":6,"type":"SCALAR"}]}')
TOML = (b"[scene]\ncamera_position = [0, 0.5, 3]\ncamera_target = [0, 0, 0]\nfov_y = 40\n"
        b"[render]\nscatter = \"viewports:3\"\n[[scene.lights]]\nposition = [1, 2, 3]\nintensity = 10\n")
SETS = [b"scene.camera_position=[0,0.5,3]", b"render.scatter=\"gbuffer\"", b"hologram.radius_scale=1.5",
        b"scene.fov_y=30", b"render.gaze=[0.1,0.2]"]
NUMBERS = [b"0", b"-1", b"1e19", b"2e18", b"nan", b"inf", b"4294967424", b"9223372036854775807", b"1e-320"]


def mutate(data, rng):
    data = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        at = rng.randrange(len(data) + 1)
        kind = rng.randrange(6)
        if kind == 0 and data:
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        elif kind == 1:
            del data[rng.randrange(len(data) + 1):]
        elif kind == 2:
            data[at:at] = bytes([rng.choice([0, 10, 13, 32, 34, 44, 91, 93, 123, 125, 255])])
        elif kind == 3:
            end = at
            while end < len(data) and chr(data[end]) in "0123456789.e":
                end += 1
            data[at:end] = rng.choice(NUMBERS)
        elif kind == 4 and data:
            n = rng.randint(1, 32)
            del data[at:at + n]
        elif data:
            start = rng.randrange(len(data))
            data[at:at] = data[start:start + rng.randint(1, 64)]
    return bytes(data)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("holo")
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=60)
    parser.add_argument("--keep", help="folder for inputs with an outcome other than 0 or 2")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    bad = 0
    with tempfile.TemporaryDirectory() as work:
        # A small render folder (2 frames) and a hologram point file, the seeds of the rest.
        run = os.path.join(work, "run")
        subprocess.run([args.holo, "render"] + SMALL + ["--input", "builtin", "--frames", "2", "--out", run],
                       check=True, stdout=subprocess.DEVNULL)
        points = os.path.join(work, "points.ply")
        subprocess.run([args.holo, "points"] + SMALL + ["--out", points], check=True, stdout=subprocess.DEVNULL)
        lut = "".join(f"{g} {6.283185307179586 * g / 256:.6f}\n" for g in range(256)).encode()

        def read(path):
            with open(path, "rb") as f:
                return f.read()

        def write(path, data):
            with open(path, "wb") as f:
                f.write(data)

        def points_command(data, name, ext, out):
            command = [args.holo, "points"] + SMALL + ["--out", out]
            if name == "toml":
                path = os.path.join(work, "run.toml")
                write(path, data)
                command.insert(2, path)
            elif name == "set":
                command += ["--set", os.fsdecode(data.replace(b"\0", b"?"))]  # argv cannot hold NUL
            else:
                path = os.path.join(work, "scene" + ext)
                write(path, data)
                command += ["--scene", path]
            return command

        def field_command(data, name, ext, out):
            path = os.path.join(work, "hologram.ply")
            write(path, data)
            return [args.holo, "field"] + SMALL[:-2] + ["--points", path, "--out", out]

        def reconstruct_command(data, name, ext, out):
            folder = os.path.join(work, "case")
            shutil.rmtree(folder, ignore_errors=True)
            shutil.copytree(run, folder)
            command = [args.holo, "reconstruct", folder, "--focus", "1mm", "--out", out]
            if name == "lut":
                path = os.path.join(work, "phase.lut")
                write(path, data)
                command += ["--set", f'encode.lut=["{path}","",""]']
            else:
                write(os.path.join(folder, {"png": "phase_g_000.png", "json": "channel_power.json",
                                            "holo.toml": "holo.toml"}[name]), data)
            return command

        formats = [("ply", ".ply", [PLY], points_command), ("obj", ".obj", [OBJ], points_command),
                   ("gltf", ".gltf", [GLTF], points_command), ("toml", ".toml", [TOML], points_command),
                   ("set", "", SETS, points_command),
                   ("hologram-ply", ".ply", [read(points)], field_command),
                   ("png", ".png", [read(os.path.join(run, "phase_g_000.png"))], reconstruct_command),
                   ("json", ".json", [read(os.path.join(run, "channel_power.json"))], reconstruct_command),
                   ("holo.toml", ".toml", [read(os.path.join(run, "holo.toml"))], reconstruct_command),
                   ("lut", ".lut", [lut], reconstruct_command)]
        for name, ext, seeds, make_command in formats:
            counts = {}
            out = os.path.join(work, "out" + (".npy" if make_command is field_command else
                                              ".png" if make_command is reconstruct_command else ".ply"))
            for case in range(args.cases):
                data = mutate(rng.choice(seeds), rng)
                command = make_command(data, name, ext, out)
                try:
                    status = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                            timeout=args.timeout).returncode
                except subprocess.TimeoutExpired:
                    status = "timeout"
                if status == 2 and os.path.exists(out):
                    status = "exit 2 with output"
                if os.path.exists(out):
                    os.remove(out)
                counts[status] = counts.get(status, 0) + 1
                if status not in (0, 2):
                    bad += 1
                    print(f"{name} case {case}: {status}", file=sys.stderr)
                    if args.keep:
                        os.makedirs(args.keep, exist_ok=True)
                        write(os.path.join(args.keep, f"{name}-{case}{ext or '.txt'}"), data)
            other = sum(v for k, v in counts.items() if k not in (0, 2))
            print(f"{name:12} {args.cases} cases: exit 0 {counts.get(0, 0)}, exit 2 {counts.get(2, 0)}, other {other}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
