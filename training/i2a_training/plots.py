"""Loss curves as a PNG (matplotlib when installed, else OpenCV)."""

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
        return _plot_cv2(path, steps, history, keys, window, title)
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


def _plot_cv2(path, steps, history, keys, window, title) -> str:
    import cv2
    w, h, pad = 1200, 700, 50
    img = np.full((h, w, 3), 255, np.uint8)
    colours = [(200, 80, 0), (0, 120, 0), (0, 0, 200), (150, 0, 150), (0, 150, 150), (80, 80, 80)]
    for i, k in enumerate(keys):
        v = np.log10(np.maximum(smooth(np.asarray(history[k], np.float64), window), 1e-6))
        lo, hi = float(v.min()), float(v.max()) + 1e-9
        x = pad + (steps - steps.min()) / max(steps.max() - steps.min(), 1) * (w - 2 * pad)
        y = h - pad - (v - lo) / (hi - lo) * (h - 2 * pad)
        pts = np.stack([x, y], 1).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], False, colours[i % len(colours)], 2)
        cv2.putText(img, f"{k} (log10 {lo:.2f}..{hi:.2f})", (pad, 25 + 20 * i),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.5, colours[i % len(colours)], 1)
    cv2.putText(img, title, (pad, h - 15), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1)
    cv2.imwrite(path, img)
    return "opencv"
