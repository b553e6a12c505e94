"""An SLM loop: render frames one after another and save each as the packed RGB image a
colour-field-sequential SLM takes, with the laser power of each channel beside it.

    PYTHONPATH=build/release/python python3 examples/python/slm_loop.py --frames 8 --out frames/
"""
import argparse
import json
import pathlib
import time

import numpy as np

import holo


def save_png(path, image):
    """8-bit RGB PNG (Pillow comes with matplotlib); .npy where it is missing."""
    try:
        from PIL import Image
    except ImportError:
        np.save(path.with_suffix(".npy"), image)
        return path.with_suffix(".npy")
    Image.fromarray(image).save(path)
    return path


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--out", default="slm_frames")
    args = parser.parse_args()

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    renderer = holo.Renderer({"slm.width": args.width, "slm.height": args.height, "render.points": args.points})
    energy, times = [], []
    for frame in range(args.frames):
        start = time.perf_counter()
        maps = renderer.render_frame(frame)          # uint8 (3, H, W)
        packed = np.ascontiguousarray(maps.transpose(1, 2, 0))  # (H, W, 3): R, G, B = the channels' maps
        times.append(time.perf_counter() - start)
        energy.append(renderer.channel_energy)
        # On hardware: hand `packed` to the SLM's display call here.
        save_png(out / f"phase_rgb_{frame:03d}.png", packed)
    power = holo.channel_powers(energy)
    (out / "channel_power.json").write_text(json.dumps({"power": power.tolist(), "wrp_energy": energy}, indent=1))
    print(f"{out}: {args.frames} frames of {args.width} x {args.height}, median "
          f"{1e3 * float(np.median(times)):.1f} ms per frame; laser power r g b of frame 0: "
          + " ".join(f"{p:.3f}" for p in power[0]))


if __name__ == "__main__":
    main()
