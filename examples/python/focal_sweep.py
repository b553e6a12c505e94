"""Render the demo scene's holograms and show what an eye sees focused at several distances.

    PYTHONPATH=build/release/python python3 examples/python/focal_sweep.py --out focal_sweep.png
"""
import argparse

import matplotlib
matplotlib.use("Agg")  # headless: the figure goes to a file
import matplotlib.pyplot as plt
import numpy as np

import holo


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--height", type=int, default=540)
    parser.add_argument("--points", type=int, default=50000)
    parser.add_argument("--frames", type=int, default=2, help="time-multiplexed frames averaged")
    parser.add_argument("--out", default="focal_sweep.png")
    args = parser.parse_args()

    config = holo.Config({"slm.width": args.width, "slm.height": args.height, "render.points": args.points})
    renderer = holo.Renderer(config)
    renderer.load_scene(None)  # the built-in demo scene (README: bunnies before a wall)
    maps, energy = [], []
    for frame in range(args.frames):
        maps.append(renderer.render_frame(frame))  # uint8 (3, H, W)
        energy.append(renderer.channel_energy)
    maps = np.stack(maps)  # (F, 3, H, W)
    power = holo.channel_powers(energy)  # each channel at its laser power, as channel_power.json

    # The scene's remapped depths span z_w - d' for d' in [d_min, d_max] (docs/config.md).
    z_w, d_min, d_max = config["hologram.wrp_distance"], config["hologram.d_min"], config["hologram.d_max"]
    focus = np.linspace(z_w - d_max, z_w - d_min, 4)
    stack = holo.reconstruct(maps, list(focus), config=config, power=power)  # (K, H, W, 3), linear

    figure, axes = plt.subplots(1, len(focus), figsize=(4 * len(focus), 4 * args.height / args.width + 0.6))
    white = np.percentile(stack.max(axis=-1), 99.5)  # one white level, as holo reconstruct scales
    for ax, z, image in zip(axes, focus, stack):
        ax.imshow(np.clip(image / white, 0, 1) ** (1 / 2.2))
        ax.set_title(f"focus {z * 1e3:.2f} mm")
        ax.axis("off")
    figure.tight_layout()
    figure.savefig(args.out, dpi=80)
    print(f"{args.out}: {len(focus)} focus distances, {renderer.counters['points']} points per frame, "
          f"{renderer.timings['total']:.1f} ms per frame")


if __name__ == "__main__":
    main()
