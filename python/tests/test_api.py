"""The module's API: configuration, renderer, arrays in and out."""
import numpy as np
import pytest

import holo


def test_config_keys_defaults_and_lookup(small):
    config = holo.Config(small)
    assert (config.width, config.height) == (320, 180)
    assert config["slm.width"] == 320
    assert config["render.points"] == 3000
    assert config["slm.pitch"] == pytest.approx(4.5e-6)  # a default (docs/config.md)
    assert "slm.width=320" in config.settings
    more = config.updated({"slm.width": 640})
    assert more.width == 640 and config.width == 320
    assert "[slm]" in config.to_toml()


def test_config_from_toml(tmp_path, small):
    path = tmp_path / "run.toml"
    path.write_text("[slm]\nwidth = 400\nheight = 200\n[render]\npoints = 100\n")
    config = holo.Config.from_toml(path, {"render.points": 200})
    assert (config.width, config.height, config["render.points"]) == (400, 200, 200)
    assert config.file == str(path)


def test_value_types_become_toml():
    config = holo.Config({"hologram.wrp_distance": 0.012, "render.occlusion": False, "render.scatter": "gbuffer",
                          "scene.camera_position": [0, 0.1, np.float32(2)], "slm.width": np.int64(64),
                          "slm.height": 48})
    assert config["hologram.wrp_distance"] == 0.012
    assert config["render.occlusion"] is False
    assert config["scene.camera_position"] == pytest.approx([0, 0.1, 2])
    assert config.width == 64


def test_render_frame_arrays(small):
    renderer = holo.Renderer(holo.Config(small))
    renderer.load_scene(None)
    maps = renderer.render_frame(0)
    assert maps.shape == (3, 180, 320) and maps.dtype == np.uint8
    assert maps.flags.c_contiguous and not maps.flags.owndata  # the C++ buffer, not a copy
    assert maps.__array_interface__["typestr"] == "|u1"
    assert len(np.unique(maps[1])) > 32
    assert renderer.timings["total"] > 0
    assert renderer.counters["points"] > 0
    energy = renderer.channel_energy
    assert len(energy) == 3 and max(energy) > 0
    again = renderer.render_frame(0)
    np.testing.assert_array_equal(maps, again)  # (seed, frame) fix every random choice
    assert not np.array_equal(maps, renderer.render_frame(1))


def test_refine_and_camera(small):
    renderer = holo.Renderer(small)
    renderer.set_camera((0, 0, 0), (0, 0, -1), fov_y=40)
    first = renderer.refine()
    renderer.refine()
    assert renderer.accumulated_batches == 2
    renderer.reset_accumulation()
    assert renderer.accumulated_batches == 0
    np.testing.assert_array_equal(renderer.refine(), first)


def test_set_changes_the_next_frame(small):
    renderer = holo.Renderer(small)
    renderer.set({"slm.width": 160, "slm.height": 90})
    assert renderer.render_frame(0).shape == (3, 90, 160)


def test_propagate_round_trip_and_encode():
    rng = np.random.default_rng(1)
    field = np.exp(1j * rng.uniform(0, 2 * np.pi, (64, 96))).astype(np.complex64)
    out = holo.propagate(field, 2e-3, 520e-9, 4.5e-6, padding="guard")
    assert out.shape == field.shape and out.dtype == np.complex64 and out.flags.c_contiguous
    back = holo.propagate(out, -2e-3, 520e-9, 4.5e-6, padding="guard")
    # Band-limited: only the passed band comes back; most of the field does.
    assert np.vdot(back, field).real / np.vdot(field, field).real > 0.5
    levels = holo.encode_phase(field)
    assert levels.dtype == np.uint8 and levels.shape == field.shape
    phase = holo.decode_phase(levels)
    wrapped = np.angle(np.exp(1j * (phase - np.angle(field))))
    assert np.max(np.abs(wrapped)) <= np.pi / 256 + 1e-5
    # float64, Fortran order: converted once, same answer.
    np.testing.assert_array_equal(holo.encode_phase(np.asfortranarray(field.astype(np.complex128))), levels)


def test_metrics():
    rng = np.random.default_rng(2)
    a = rng.uniform(0, 1, (32, 40, 3)).astype(np.float32)
    assert holo.metrics.psnr(a, a) == float("inf")
    assert holo.metrics.ssim(a, a) == pytest.approx(1.0)
    assert holo.metrics.flip(a, a) == pytest.approx(0.0, abs=1e-7)
    b = np.clip(a + rng.normal(0, 0.05, a.shape), 0, 1)
    mse = np.mean((a.astype(np.float64) - b) ** 2)
    assert holo.metrics.psnr(b, a) == pytest.approx(10 * np.log10(1 / mse), rel=1e-6)
    assert 0 < holo.metrics.ssim(b, a) < 1
    flip_map = holo.metrics.flip_map(b, a)
    assert flip_map.shape == (32, 40) and flip_map.dtype == np.float32
    assert holo.metrics.flip(b, a) == pytest.approx(float(flip_map.mean()), rel=1e-5)


def test_channel_powers():
    power = holo.channel_powers([[2.0, 1.0, 0.5], [4.0, 2.0, 0.0]])
    np.testing.assert_allclose(power, [[0.5, 0.25, 0.125], [1.0, 0.5, 0.0]])


def test_reconstruct_focal_stack(small):
    config = holo.Config(small)
    maps = holo.Renderer(config).render_frame(0)
    one = holo.reconstruct(maps, 5e-3, config=config)
    assert one.shape == (180, 320, 3) and one.dtype == np.float32 and one.flags.c_contiguous
    stack = holo.reconstruct(maps[None], [5e-3, 8e-3], config=config)
    assert stack.shape == (2, 180, 320, 3)
    np.testing.assert_array_equal(stack[0], one)
    # Without a config: the defaults at the maps' size.
    np.testing.assert_array_equal(holo.reconstruct(maps, 5e-3), one)


def test_vulkan_devices():
    devices = holo.vulkan_devices()
    if not devices:
        pytest.skip("no Vulkan device here")
    assert sum(d["chosen"] for d in devices) == 1
    chosen = next(d for d in devices if d["chosen"])
    assert chosen["usable"] and chosen["why"] == ""
    by_index = holo.vulkan_devices(str(chosen["index"]))
    assert [d["chosen"] for d in by_index] == [d["chosen"] for d in devices]
    with pytest.raises(holo.Error, match='render.device = "no such device"'):
        holo.vulkan_devices("no such device")
