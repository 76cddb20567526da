"""Independent brute-force geometry for the tests (no drake_gov code)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull


def hull_violation(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """How far each point lies outside conv(vertices) (0 inside), any dimension.

    Works for lower-dimensional hulls too: the distance off the affine span
    plus the facet violation inside it (a lower bound of the true distance
    that is 0 exactly for contained points, and for full-rank facets equals
    the largest facet violation).
    """
    origin = vertices[0]
    rel_v = vertices - origin
    rel_p = points - origin
    u, s, vt = np.linalg.svd(rel_v, full_matrices=False)
    scale = max(1.0, float(np.abs(rel_v).max()))
    rank = int(np.sum(s > 1e-9 * scale))
    if rank == 0:
        return np.linalg.norm(rel_p, axis=1)
    basis = vt[:rank]
    coords_v = rel_v @ basis.T
    coords_p = rel_p @ basis.T
    off_span = np.linalg.norm(rel_p - coords_p @ basis, axis=1)
    if rank == 1:
        low, high = coords_v.min(), coords_v.max()
        inside = np.maximum(0.0, np.maximum(low - coords_p[:, 0], coords_p[:, 0] - high))
    else:
        hull = ConvexHull(coords_v)
        inside = np.maximum(0.0, (coords_p @ hull.equations[:, :-1].T + hull.equations[:, -1]).max(axis=1))
    return np.sqrt(off_span ** 2 + inside ** 2)


def support(vertices: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """max over conv(vertices) of w.x for each row w of directions."""
    return (directions @ vertices.T).max(axis=1)


def unit_directions(dim: int, count: int, rng) -> np.ndarray:
    if dim == 2:
        angles = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
        return np.column_stack([np.cos(angles), np.sin(angles)])
    w = rng.normal(size=(count, dim))
    return w / np.linalg.norm(w, axis=1)[:, None]


def sample_hull_boundary(vertices: np.ndarray, per_edge: int) -> np.ndarray:
    """Dense points on every segment between two vertices (covers the hull boundary in 2-D
    and the edges in 3-D), plus the vertices."""
    k = vertices.shape[0]
    t = np.linspace(0.0, 1.0, per_edge)[:, None]
    pieces = [vertices]
    for i in range(k):
        for j in range(i + 1, k):
            pieces.append(vertices[i] + t * (vertices[j] - vertices[i]))
    return np.vstack(pieces)


def sample_triangles(vertices: np.ndarray, per_side: int) -> np.ndarray:
    """Dense points on every triangle of vertex triples (3-D boundary faces among them)."""
    k = vertices.shape[0]
    a, b = np.meshgrid(np.linspace(0, 1, per_side), np.linspace(0, 1, per_side))
    keep = a + b <= 1.0
    a, b = a[keep][:, None], b[keep][:, None]
    pieces = [vertices]
    for i in range(k):
        for j in range(i + 1, k):
            for m in range(j + 1, k):
                pieces.append(vertices[i] + a * (vertices[j] - vertices[i]) + b * (vertices[m] - vertices[i]))
    return np.vstack(pieces)


def meshcat_commands(html: str) -> bytes:
    """The msgpack commands meshcat's StaticHtml embeds, decoded from their base64 data URLs."""
    import base64
    import re

    chunks = re.findall(r"base64,([A-Za-z0-9+/=]+)\"", html)
    return b"".join(base64.b64decode(c) for c in chunks)


def file_error_message(tmp_path, text: str, load, error) -> str:
    """The message ``load(path)`` raises as ``error`` for a file holding ``text``, checked to be
    one line that starts with the file's path."""
    import pytest

    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(error) as caught:
        load(path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(str(path)), message
    return message
