"""holo: phase-only holograms for spatial light modulators, rendered from 3D scenes.

The same library as the `holo` command, speaking NumPy (docs/python.md):

    import holo
    config = holo.Config({"slm.width": 960, "slm.height": 540, "render.points": 20000})
    renderer = holo.Renderer(config)
    renderer.load_scene(None)             # the built-in demo scene
    maps = renderer.render_frame(0)       # uint8 (3, H, W): r, g, b phase maps
    image = holo.reconstruct(maps, 8.75e-3, config=config)  # float32 (H, W, 3)

Distances are metres, angles radians (fov_y degrees), as in docs/config.md. Bad input raises
holo.Error, a ValueError, with the CLI's one-line message.
"""
import atexit as _atexit

from ._holo import (Config, Error, Renderer, __version__, channel_powers, decode_phase, encode_phase, point_field,
                    points, propagate, reconstruct, vulkan_devices)
from . import metrics

__all__ = ["Config", "Error", "Renderer", "channel_powers", "decode_phase", "encode_phase", "metrics", "point_field",
           "points", "propagate", "reconstruct", "vulkan_devices", "__version__"]

# Computations run on worker threads (so that Ctrl-C interrupts a wait); they finish before the
# interpreter goes.
from ._holo import _shutdown
_atexit.register(_shutdown)
del _shutdown
