#!/usr/bin/env python3
"""Writes examples/fields/asphalt_photo.png: a picture of asphalt made here
(no photograph of anyone's), as a camera would see it from above under an
overcast sky. Every part of it is periodic over the image, so it tiles.

    python3 scripts/asphalt_photo.py [OUT.png] [SIZE]

Binder: dark grey with a fine grain. Aggregate: stones of a few millimetres,
lighter and warmer, each a soft disc with its own grey; a few bright quartz
chips. A large, faint swell of wear. Drawn with a fixed seed: the same
picture each time.
"""
import sys

import numpy as np
from PIL import Image


def periodic_noise(rng, n, scale):
    """Gaussian noise low-passed in frequency: periodic over n x n."""
    white = rng.standard_normal((n, n))
    f = np.fft.fftfreq(n)
    fx, fy = np.meshgrid(f, f)
    r = np.sqrt(fx * fx + fy * fy) * n
    filt = np.exp(-(r / scale) ** 2)
    out = np.real(np.fft.ifft2(np.fft.fft2(white) * filt))
    return (out - out.mean()) / (out.std() + 1e-9)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "examples/fields/asphalt_photo.png"
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 256
    rng = np.random.default_rng(20211)
    grain = periodic_noise(rng, n, n / 3)
    swell = periodic_noise(rng, n, 3)
    lum = 0.075 + 0.012 * grain + 0.01 * swell
    tint = np.zeros((n, n, 3))
    yy, xx = np.mgrid[0:n, 0:n]
    # stones, wrapping round the edges
    for _ in range(int(n * n / 55)):
        cx, cy = rng.uniform(0, n, 2)
        rad = rng.uniform(0.8, 2.6) * n / 256
        grey = rng.uniform(0.11, 0.24)
        dx = (xx - cx + n / 2) % n - n / 2
        dy = (yy - cy + n / 2) % n - n / 2
        w = np.clip(1.2 - np.sqrt(dx * dx + dy * dy) / rad, 0.0, 1.0)
        lum = lum * (1 - w) + grey * w
        tint[..., 0] += w * 0.012
        tint[..., 2] -= w * 0.006
    # quartz chips
    for _ in range(int(n * n / 2000)):
        x, y = rng.integers(0, n, 2)
        lum[y, x] = rng.uniform(0.35, 0.5)
    rgb = np.stack([lum + tint[..., 0], lum * 0.99, lum * 0.97 + tint[..., 2]], axis=2)
    rgb = np.clip(rgb, 0, 1)
    srgb = np.where(rgb <= 0.0031308, rgb * 12.92, 1.055 * rgb ** (1 / 2.4) - 0.055)
    Image.fromarray((srgb * 255 + 0.5).astype(np.uint8)).save(out)
    print(f"wrote {out} ({n}x{n})")


if __name__ == "__main__":
    main()
