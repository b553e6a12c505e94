"""Shared pieces of the Python tests: the holo executable, small configurations, PLY reading."""
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

# Small sizes: every test runs in well under a second or two.
SMALL = {"slm.width": 320, "slm.height": 180, "render.points": 3000, "render.seed": 7}


def holo_binary():
    path = os.environ.get("HOLO_BINARY", str(ROOT / "build" / "release" / "holo"))
    if not os.path.exists(path):
        pytest.skip(f"{path}: no holo executable (set HOLO_BINARY)")
    return path


def set_flags(keys):
    """--set flags for a dict of keys, the same text as holo.Config turns them into."""
    import holo
    flags = []
    for assignment in holo.Config(keys).settings:
        flags += ["--set", assignment]
    return flags


def run_holo(*args, check=True):
    result = subprocess.run([holo_binary(), *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"holo {' '.join(map(str, args))}: status {result.returncode}: {result.stderr}")
    return result


def read_ply(path):
    """A binary little-endian PLY's vertex element as a dict of arrays."""
    data = pathlib.Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    types = {"double": "<f8", "float": "<f4", "uchar": "u1", "int": "<i4", "uint": "<u4"}
    fields, count = [], 0
    for line in data[:end].decode().splitlines():
        words = line.split()
        if words[:2] == ["element", "vertex"]:
            count = int(words[2])
        elif words and words[0] == "property":
            fields.append((words[2], types[words[1]]))
    table = np.frombuffer(data, dtype=np.dtype(fields), count=count, offset=end)
    return {name: table[name].copy() for name, _ in fields}


def read_png_grey(path):
    """An 8-bit grey PNG as uint8 (H, W) (matplotlib gives v / 255 in float32, exactly)."""
    import matplotlib.image
    image = matplotlib.image.imread(str(path))
    return np.round(image * 255.0).astype(np.uint8)


@pytest.fixture
def small():
    return dict(SMALL)
