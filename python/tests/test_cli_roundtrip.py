"""The module and the holo command give the same bytes for the same configuration and seed."""
import json

import numpy as np

import holo
from conftest import read_ply, read_png_grey, run_holo, set_flags


def test_render_frames_match_holo_render(tmp_path, small):
    keys = dict(small, **{"render.frames": 2})
    run_holo("render", *set_flags(keys), "--out", tmp_path / "out")
    renderer = holo.Renderer(holo.Config(keys))
    energies = []
    for frame in range(2):
        maps = renderer.render_frame(frame)
        energies.append(renderer.channel_energy)
        for c, name in enumerate("rgb"):
            expected = read_png_grey(tmp_path / "out" / f"phase_{name}_{frame:03d}.png")
            np.testing.assert_array_equal(maps[c], expected, err_msg=f"frame {frame} channel {name}")
    # The per-channel powers of channel_power.json.
    saved = json.loads((tmp_path / "out" / "channel_power.json").read_text())
    np.testing.assert_allclose(holo.channel_powers(energies), saved["power"], rtol=1e-12)
    np.testing.assert_allclose(energies, saved["wrp_energy"], rtol=1e-12)


def test_points_match_holo_points(tmp_path, small):
    run_holo("points", *set_flags(small), "--out", tmp_path / "p.ply")
    expected = read_ply(tmp_path / "p.ply")
    got = holo.points(holo.Config(small))
    assert set(got) == set(expected)
    for name, column in expected.items():
        assert got[name].dtype == column.dtype, name
        np.testing.assert_array_equal(got[name], column, err_msg=name)


def test_point_field_matches_holo_field(tmp_path, small):
    run_holo("points", *set_flags(small), "--out", tmp_path / "p.ply")
    p = read_ply(tmp_path / "p.ply")
    config = holo.Config(small)
    for flags, propagate in (([], True), (["--no-propagate"], False)):
        run_holo("field", *set_flags(small), "--points", tmp_path / "p.ply", "--channel", "g", *flags,
                 "--out", tmp_path / "f.npy")
        expected = np.load(tmp_path / "f.npy")
        fields = holo.point_field(p["x"], p["y"], p["z"], p["amplitude"], p["phase"], p["channel"], config,
                                  propagate=propagate)
        assert fields.shape == (3, 180, 320) and fields.dtype == np.complex64
        assert fields[1].tobytes() == expected.tobytes()
        green = p["channel"] == 1
        single = holo.point_field(p["x"][green], p["y"][green], p["z"][green], p["amplitude"][green],
                                  p["phase"][green], "g", config, propagate=propagate)
        assert single.tobytes() == expected.tobytes()


def test_reconstruct_matches_holo_reconstruct(tmp_path, small):
    run_holo("render", *set_flags(small), "--out", tmp_path / "out")
    run_holo("reconstruct", tmp_path / "out", "--focus", "6mm", "--pupil", "0.2,0,0.5",
             "--out", tmp_path / "r.png", "--linear", tmp_path / "r.npy")
    expected = np.load(tmp_path / "r.npy")
    config = holo.Config(small)
    maps = np.stack([read_png_grey(tmp_path / "out" / f"phase_{c}_000.png") for c in "rgb"])
    power = json.loads((tmp_path / "out" / "channel_power.json").read_text())["power"]
    image = holo.reconstruct(maps, 6e-3, (0.2, 0, 0.5), config=config, power=power)
    assert image.shape == expected.shape == (180, 320, 3)
    assert image.tobytes() == expected.astype(np.float32).tobytes()
