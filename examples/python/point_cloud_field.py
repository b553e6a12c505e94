"""The field of a NumPy point cloud, from holo and from a direct NumPy sum of Eq. 6.

Each point at (x, y) and depth d' behind the WRP adds a exp(j (k R + phi)) to every WRP pixel
within rho <= r d' tan(theta_max) (Eq. 5), R = sqrt(rho^2 + d'^2): with the paper's constant
amplitude (hologram.amplitude = "paper") and without propagation, point_field is that sum on
the SLM's window of the WRP.

    PYTHONPATH=build/release/python python3 examples/python/point_cloud_field.py
"""
import argparse

import numpy as np

import holo


def direct_sum(x, y, depth, amplitude, phase, width, height, pitch, wavelength, radius_scale=1.0):
    """Eq. 6 in double, pixel by pixel (DESIGN.md pixel centres: row 0 at the top)."""
    columns = (np.arange(width) - 0.5 * (width - 1)) * pitch
    rows = (0.5 * (height - 1) - np.arange(height)) * pitch
    px, py = np.meshgrid(columns, rows)
    k = 2 * np.pi / wavelength
    tan_theta = np.tan(np.arcsin(wavelength / (2 * pitch)))
    field = np.zeros((height, width), np.complex128)
    for xi, yi, di, ai, phi in zip(x, y, depth, amplitude, phase):
        rho = np.hypot(px - xi, py - yi)
        inside = rho <= radius_scale * di * tan_theta
        r = np.sqrt(rho[inside] ** 2 + di ** 2)
        field[inside] += ai * np.exp(1j * (k * r + phi))
    return field


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--height", type=int, default=192)
    args = parser.parse_args()

    config = holo.Config({"slm.width": args.width, "slm.height": args.height, "hologram.amplitude": "paper"})
    pitch, z_w = config["slm.pitch"], config["hologram.wrp_distance"]
    wavelength = config["slm.wavelengths"][1]  # green
    rng = np.random.default_rng(5)
    n = args.points
    # A cloud of float32 points (any float dtype goes in), 0.2 to 1 mm behind the WRP.
    x = rng.uniform(-0.4, 0.4, n).astype(np.float32) * args.width * pitch
    y = rng.uniform(-0.4, 0.4, n).astype(np.float32) * args.height * pitch
    depth = rng.uniform(2e-4, 1e-3, n)
    amplitude = rng.uniform(0.5, 1.0, n).astype(np.float32)
    phase = rng.uniform(0, 2 * np.pi, n).astype(np.float32)

    field = holo.point_field(x, y, z_w - depth, amplitude, phase, "g", config, propagate=False)
    reference = direct_sum(x.astype(np.float64), y.astype(np.float64), depth, amplitude, phase, args.width,
                           args.height, pitch, wavelength)
    error = np.linalg.norm(field - reference) / np.linalg.norm(reference)
    print(f"{n} points on {args.width} x {args.height}: relative L2 difference holo vs NumPy {error:.2e}")
    if not error < 1e-4:
        raise SystemExit(f"point_cloud_field: difference {error:.2e} is above 1e-4")

    slm = holo.point_field(x, y, z_w - depth, amplitude, phase, "g", config)  # propagated to the SLM
    levels = holo.encode_phase(slm)
    print(f"SLM field {slm.shape} {slm.dtype}, phase levels {levels.dtype} in [{levels.min()}, {levels.max()}]")


if __name__ == "__main__":
    main()
