"""Colour encodings. Frames and scenes store linear RGB (physically additive, what mixing
liquids and lighting need); screens, images and most file formats want sRGB-encoded values.
The transfer function is the one of IEC 61966-2-1 (the sRGB standard)."""

from __future__ import annotations

import numpy as np


def linear_to_srgb(rgb) -> np.ndarray:
    """Linear RGB in [0, 1] (any shape) -> sRGB-encoded floats in [0, 1] (float32)."""
    c = np.clip(np.asarray(rgb, dtype=np.float32), 0.0, 1.0)
    return np.where(
        c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4, dtype=np.float32) - 0.055
    ).astype(np.float32)


def linear_to_srgb8(rgb) -> np.ndarray:
    """Linear RGB in [0, 1] (any shape) -> sRGB 0-255 as uint8, rounded to nearest."""
    return np.round(linear_to_srgb(rgb) * 255.0).astype(np.uint8)


def srgb_to_linear(srgb) -> np.ndarray:
    """sRGB-encoded floats in [0, 1] (any shape) -> linear RGB (float32)."""
    c = np.clip(np.asarray(srgb, dtype=np.float32), 0.0, 1.0)
    return np.where(c <= 0.04045, c / 12.92, np.power((c + 0.055) / 1.055, 2.4)).astype(np.float32)


__all__ = ["linear_to_srgb", "linear_to_srgb8", "srgb_to_linear"]
