#!/usr/bin/env python3
"""Where two renders of one frame differ: the share of |a - b| (mean over channels) that lies on
the edges of `a`, pixels whose luminance gradient (central differences) exceeds a threshold.

    scripts/edge-share.py A.png B.png

Prints, per threshold, the share of pixels that are edges and the share of the difference on
them. Needs python3-numpy and python3-pil (Debian), which the tests do not.
"""
import sys

import numpy as np
from PIL import Image


def load(path):
    return np.asarray(Image.open(path).convert("RGB"), dtype=float) / 255.0


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: edge-share.py A.png B.png")
    a, b = load(sys.argv[1]), load(sys.argv[2])
    if a.shape != b.shape:
        sys.exit(f"the images differ in size: {a.shape} and {b.shape}")
    difference = np.abs(a - b).mean(axis=2)
    luminance = a.mean(axis=2)
    gx = np.zeros_like(luminance)
    gy = np.zeros_like(luminance)
    gx[:, 1:-1] = luminance[:, 2:] - luminance[:, :-2]
    gy[1:-1, :] = luminance[2:, :] - luminance[:-2, :]
    gradient = np.hypot(gx, gy)
    total = difference.sum()
    print(f"mean |a - b| {difference.mean():.5f}")
    for threshold in (0.05, 0.1, 0.2):
        edges = gradient > threshold
        share = difference[edges].sum() / total if total > 0 else 0.0
        print(f"gradient > {threshold}: {edges.mean():.3f} of the pixels, {share:.3f} of the difference")


if __name__ == "__main__":
    main()
