"""Loss curves as a PNG (matplotlib when installed, else a plain numpy/zlib
rendering of the curves)."""

from __future__ import annotations

from typing import Dict, List

import numpy as np


def smooth(v: np.ndarray, window: int) -> np.ndarray:
    if len(v) < window or window < 2:
        return v
    c = np.cumsum(np.insert(v, 0, 0.0))
    head = c[1:window] / np.arange(1, window)
    return np.concatenate([head, (c[window:] - c[:-window]) / window])


def plot_losses(path: str, history: Dict[str, List[float]], title: str) -> str:
    """history: 'step' and loss columns. Returns the backend used."""
    steps = np.asarray(history["step"], dtype=np.float64)
    keys = [k for k in ("total", "diffusion", "position", "rotation", "openness", "soft")
            if k in history and len(history[k]) == len(steps)]
    window = max(1, len(steps) // 50)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return _plot_plain(path, steps, history, keys, window, title)
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, k in zip(axes.flat, keys):
        v = np.asarray(history[k], dtype=np.float64)
        ax.plot(steps, v, color="0.8", linewidth=0.5)
        ax.plot(steps, smooth(v, window), color="C0")
        ax.set_title(k)
        ax.set_xlabel("step")
        if k != "soft" and np.all(v > 0):
            ax.set_yscale("log")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return "matplotlib"


def write_png(path: str, img: np.ndarray) -> None:
    """(H, W, 3) uint8 -> PNG with zlib only (no imaging library needed)."""
    import struct
    import zlib
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(h))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def _plot_plain(path, steps, history, keys, window, title) -> str:
    """Without matplotlib: each smoothed curve, log10-scaled to its own range,
    in its own colour on one white canvas (no text)."""
    w, h, pad = 900, 500, 20
    img = np.full((h, w, 3), 255, np.uint8)
    colours = [(0, 80, 200), (0, 120, 0), (200, 0, 0), (150, 0, 150), (0, 150, 150), (80, 80, 80)]
    span = max(float(steps.max() - steps.min()), 1.0)
    for i, k in enumerate(keys):
        v = np.log10(np.maximum(smooth(np.asarray(history[k], np.float64), window), 1e-6))
        lo, hi = float(v.min()), float(v.max()) + 1e-9
        xs = pad + (steps - steps.min()) / span * (w - 2 * pad)
        ys = h - pad - (v - lo) / (hi - lo) * (h - 2 * pad)
        # Dense samples along each segment stand in for line drawing.
        for j in range(len(xs) - 1):
            n = int(max(abs(xs[j + 1] - xs[j]), abs(ys[j + 1] - ys[j]))) + 1
            px = np.linspace(xs[j], xs[j + 1], n).astype(int)
            py = np.linspace(ys[j], ys[j + 1], n).astype(int)
            img[np.clip(py, 0, h - 1), np.clip(px, 0, w - 1)] = colours[i % len(colours)]
        if len(xs) == 1:
            img[int(ys[0]), int(xs[0])] = colours[i % len(colours)]
    write_png(path, img)
    return "plain (no matplotlib; curves " + ", ".join(keys) + " in colour order blue, green, red, purple, teal, grey; log10, each scaled to its own range)"
