"""Bad input raises holo.Error (a ValueError) with the CLI's one-line message, never a crash."""
import numpy as np
import pytest

import holo
from conftest import run_holo


def cli_message(*args):
    result = run_holo(*args, check=False)
    assert result.returncode == 2
    line = result.stderr.strip()
    assert line.startswith("holo: ")
    return line[len("holo: "):]


@pytest.mark.parametrize("key, value, flag", [("slm.widht", 960, "slm.widht=960"), ("slm.width", -5, "slm.width=-5"),
                                              ("render.points", "many", "render.points=many"),
                                              ("hologram.trig", "exact", 'hologram.trig="exact"')])
def test_bad_keys_give_the_cli_message(key, value, flag):
    with pytest.raises(holo.Error) as error:
        holo.Config({key: value})
    assert isinstance(error.value, ValueError)
    assert str(error.value) == cli_message("info", "--set", flag)


def test_bad_config_types():
    with pytest.raises(holo.Error, match="expected a dict"):
        holo.Config(["slm.width=3"])
    with pytest.raises(holo.Error, match="not a dotted key"):
        holo.Config({"slm.width=3": 1})
    with pytest.raises(holo.Error):
        holo.Config({"slm.width": None})
    with pytest.raises(holo.Error, match="no-such.toml"):
        holo.Config.from_toml("no-such.toml")


def test_renderer_errors_leave_it_usable():
    renderer = holo.Renderer({"slm.width": 64, "slm.height": 48, "render.points": 200})
    with pytest.raises(holo.Error, match="render.points"):
        renderer.set({"render.points": -1})
    with pytest.raises(holo.Error, match="negative"):
        renderer.render_frame(-1)
    with pytest.raises(holo.Error, match="no-such-scene.glb"):
        renderer.load_scene("no-such-scene.glb")
    assert renderer.render_frame(0).shape == (3, 48, 64)


def points(n=10):
    rng = np.random.default_rng(3)
    return dict(x=rng.uniform(-1e-4, 1e-4, n), y=rng.uniform(-1e-4, 1e-4, n), z=rng.uniform(0.002, 0.008, n),
                amplitude=np.ones(n), phase=np.zeros(n), channel="g")


SMALL = {"slm.width": 64, "slm.height": 48}


def test_point_field_bad_arrays():
    good = points()
    holo.point_field(**good, config=SMALL)
    cases = [
        (dict(x=good["x"].astype(np.complex64)), "point_field: x: dtype complex64 is not real numbers"),
        (dict(y=np.array(["a"] * 10)), "point_field: y: dtype <U1 is not real numbers"),
        (dict(z=good["z"].reshape(2, 5)), r"point_field: z: shape \(2, 5\): expected one value per point"),
        (dict(amplitude=np.ones(9)), "point_field: points: 'amplitude' has 9 values, 'x' has 10"),
        (dict(phase=np.where(np.arange(10) == 4, np.nan, 0.0)), "point_field: point 4 property 'phase' = nan: not finite"),
        (dict(amplitude=-np.ones(10)), "point_field: point 0 property 'amplitude' = -1: must be finite and >= 0"),
        (dict(z=np.full(10, 0.02)), "point 0 property 'z' = 0.02: in front of the WRP at z_w = 0.01"),
        (dict(channel="k"), "channel"),
        (dict(channel=np.full(10, 3)), "point_field: point 0 property 'channel' = 3: must be 0, 1 or 2"),
    ]
    for change, message in cases:
        with pytest.raises(holo.Error, match=message):
            holo.point_field(**dict(good, **change), config=SMALL)


def test_field_functions_bad_arrays():
    field = np.ones((16, 16), np.complex64)
    with pytest.raises(holo.Error, match=r"shape \(16,\): expected a 2-D"):
        holo.propagate(field[0], 1e-3, 520e-9, 4.5e-6)
    with pytest.raises(holo.Error, match="element 17 is not finite"):
        bad = field.copy()
        bad[1, 1] = np.inf
        holo.propagate(bad, 1e-3, 520e-9, 4.5e-6)
    with pytest.raises(holo.Error, match="wavelength"):
        holo.propagate(field, 1e-3, 20e-6, 4.5e-6)
    with pytest.raises(holo.Error, match="padding = huge"):
        holo.propagate(field, 1e-3, 520e-9, 4.5e-6, padding="huge")
    with pytest.raises(holo.Error, match="not numbers"):
        holo.encode_phase(np.array([["a"]]))
    with pytest.raises(holo.Error, match="lut: 10 phase values, 256 expected"):
        holo.encode_phase(field, lut=np.zeros(10))
    with pytest.raises(holo.Error, match="uint8"):
        holo.reconstruct(np.zeros((3, 16, 16), np.float32), 1e-3)
    with pytest.raises(holo.Error, match=r"expected \(3, H, W\)"):
        holo.reconstruct(np.zeros((2, 16, 16), np.uint8), 1e-3)
    with pytest.raises(holo.Error, match="16 x 16 pixels, the SLM has 64 x 48"):
        holo.reconstruct(np.zeros((3, 16, 16), np.uint8), 1e-3, config=SMALL)
    with pytest.raises(holo.Error, match="focus = nan"):
        holo.reconstruct(np.zeros((3, 16, 16), np.uint8), float("nan"))
    with pytest.raises(holo.Error, match="image is 8 x 8 x 3, reference 8 x 9 x 3"):
        holo.metrics.psnr(np.zeros((8, 8, 3)), np.zeros((8, 9, 3)))
    with pytest.raises(holo.Error, match="FLIP takes linear RGB"):
        holo.metrics.flip(np.zeros((8, 8)), np.zeros((8, 8)))
