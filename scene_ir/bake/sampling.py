"""Deterministic sample patterns of the bake: evenly spread unit vectors, cosine-weighted hemispheres, tangent frames."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["cosine_hemisphere", "fibonacci_sphere", "tangent_frame"]


def fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` evenly spread unit vectors."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = math.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


def cosine_hemisphere(n: int) -> np.ndarray:
    """Deterministic cosine-weighted directions about +z (a Fibonacci spiral on the unit disc, lifted)."""
    i = np.arange(n) + 0.5
    r = np.sqrt(i / n)
    phi = math.pi * (1 + 5**0.5) * i
    x, y = r * np.cos(phi), r * np.sin(phi)
    return np.stack([x, y, np.sqrt(np.maximum(0.0, 1 - x * x - y * y))], axis=-1)


def tangent_frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) completing each unit normal ``n`` (..., 3) to a right-handed frame (t1 × t2 = n)."""
    a = np.where(np.abs(n[..., 0:1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    t = np.cross(n, a)
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    return t, np.cross(n, t)
