"""Image quality of a reconstruction against a reference (docs/evaluation.md): PSNR and SSIM as
scikit-image computes them, and LDR-FLIP. Images are (H, W) or (H, W, C) arrays, linear."""
from ._holo import metrics as _metrics

psnr = _metrics.psnr
ssim = _metrics.ssim
flip = _metrics.flip
flip_map = _metrics.flip_map

__all__ = ["psnr", "ssim", "flip", "flip_map"]
