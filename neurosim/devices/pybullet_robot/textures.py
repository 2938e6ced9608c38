"""Procedural textures for the pybullet worlds, made from a seed and cached as PNG files.

Nothing is downloaded or shipped: each texture is drawn with numpy and OpenCV from
``numpy.random.default_rng([seed, salt])`` and written once into the cache directory
(``$NEUROSIM_CACHE/textures`` or ``~/.cache/neurosim/textures``), keyed by style, seed and
size. The same seed always gives the same image.

Styles
------
``wall``      posters, stripes, blobs and checker patches on a plain paint: rich in corners and
              edges, so that a point-of-interest detector finds many stable features;
``floor``     a mild tiling (low contrast), so the ground does not dominate the features;
``ground``    outdoor grass/gravel: mild noise and a few patches;
``building``  a facade: a grid of windows, a door, bands and a few signs;
``foliage``   green blobs (tree crowns);
``bark``      vertical brown streaks (tree trunks).
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import cv2
import numpy as np

VERSION = 2          # bump when the drawing changes, so stale cache files are not reused
MAX_SIDE = 1024      # pixels


def cache_dir() -> Path:
    root = os.environ.get("NEUROSIM_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "neurosim"
    d = base / "textures"
    try:
        d.mkdir(parents=True, exist_ok=True)
        return d
    except OSError:                                   # read-only home: fall back to a temp dir
        d = Path(tempfile.gettempdir()) / "neurosim-textures"
        d.mkdir(parents=True, exist_ok=True)
        return d


def texture_size(width_m: float, height_m: float, px_per_m: float = 100.0,
                 max_side: int = MAX_SIDE) -> tuple[int, int]:
    """Pixel size for a surface of ``width_m`` x ``height_m`` metres (each side 16 .. max_side, the
    aspect ratio kept when a side is capped)."""
    w, h = width_m * px_per_m, height_m * px_per_m
    scale = min(1.0, max_side / max(w, h))
    return int(np.clip(round(w * scale), 16, max_side)), int(np.clip(round(h * scale), 16, max_side))


def _colour(rng, lo=0, hi=255) -> tuple[int, int, int]:
    return tuple(int(v) for v in rng.integers(lo, hi, 3))


def _contrasting(rng, base) -> tuple[int, int, int]:
    """A random colour whose grey level differs from ``base``'s by at least 50 (the camera sees grey)."""
    lum = lambda c: 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]          # noqa: E731
    for _ in range(20):
        c = _colour(rng)
        if abs(lum(c) - lum(base)) >= 50:
            break
    return c


def _wall(rng, w, h):
    img = np.empty((h, w, 3), np.uint8)
    paint = _colour(rng, 90, 200)
    img[:] = paint
    n = max(8, int(w * h / 2500))                                     # about one feature per 50 x 50 px
    for _ in range(n):
        kind = rng.integers(0, 5)
        x, y = int(rng.integers(0, w)), int(rng.integers(0, h))
        s = int(rng.integers(max(4, h // 20), max(6, h // 3)))
        c = _contrasting(rng, paint)
        if kind == 0:                                                 # filled rectangle (a poster)
            cv2.rectangle(img, (x, y), (x + s, y + int(s * rng.uniform(0.5, 1.6))), c, -1)
        elif kind == 1:                                               # outlined rectangle (a frame)
            cv2.rectangle(img, (x, y), (x + s, y + s), c, int(rng.integers(2, 6)))
        elif kind == 2:                                               # a line
            a = rng.uniform(0, np.pi)
            d = (int(s * 2 * np.cos(a)), int(s * 2 * np.sin(a)))
            cv2.line(img, (x - d[0], y - d[1]), (x + d[0], y + d[1]), c, int(rng.integers(2, 8)))
        elif kind == 3:                                               # a blob
            cv2.ellipse(img, (x, y), (s // 2 + 1, int(s * rng.uniform(0.2, 0.6)) + 1),
                        float(rng.uniform(0, 180)), 0, 360, c, -1)
        else:                                                         # a checker patch
            cell = max(3, s // 4)
            c2 = _colour(rng)
            for i in range(4):
                for j in range(4):
                    cv2.rectangle(img, (x + i * cell, y + j * cell), (x + (i + 1) * cell, y + (j + 1) * cell),
                                  c if (i + j) % 2 else c2, -1)
    return img


def _floor(rng, w, h):
    base = np.array(_colour(rng, 120, 170), float)
    img = np.empty((h, w, 3), float)
    img[:] = base
    tile = max(8, w // 8)
    yy, xx = np.mgrid[0:h, 0:w]
    img += ((xx // tile + yy // tile) % 2)[..., None] * 12.0 - 6.0   # mild checker
    img += rng.normal(0, 4, (h, w, 1))
    grout = (xx % tile < 2) | (yy % tile < 2)
    img[grout] -= 25
    return np.clip(img, 0, 255).astype(np.uint8)


def _ground(rng, w, h):
    base = np.array([70, 110, 80], float) + rng.normal(0, 10, 3)        # greenish (RGB)
    img = np.empty((h, w, 3), float)
    img[:] = base
    img += cv2.resize(rng.normal(0, 12, (h // 8 + 1, w // 8 + 1, 1)).astype(np.float32), (w, h))[..., None]
    img += rng.normal(0, 5, (h, w, 1))
    return np.clip(img, 0, 255).astype(np.uint8)


def _building(rng, w, h):
    img = np.empty((h, w, 3), np.uint8)
    img[:] = _colour(rng, 80, 210)
    floors = int(rng.integers(3, 9))
    cols = int(rng.integers(4, 14))
    fh, cw = h / floors, w / cols
    glass = _colour(rng, 10, 90)
    for i in range(floors):
        for j in range(cols):
            if rng.random() < 0.15:
                continue
            x0, y0 = int(j * cw + cw * 0.2), int(i * fh + fh * 0.25)
            x1, y1 = int((j + 1) * cw - cw * 0.2), int((i + 1) * fh - fh * 0.2)
            cv2.rectangle(img, (x0, y0), (x1, y1), glass if rng.random() < 0.8 else _colour(rng), -1)
    for _ in range(int(rng.integers(1, 4))):                          # bands and signs
        y = int(rng.integers(0, h))
        cv2.rectangle(img, (0, y), (w, y + max(2, h // 40)), _colour(rng), -1)
        x = int(rng.integers(0, w))
        cv2.rectangle(img, (x, y), (x + w // 6, y + h // 12), _colour(rng), -1)
    dx = int(rng.integers(0, max(1, w - w // 8)))
    cv2.rectangle(img, (dx, h - h // floors), (dx + max(2, w // 12), h), _colour(rng, 0, 80), -1)
    return img


def _foliage(rng, w, h):
    img = np.empty((h, w, 3), np.uint8)
    img[:] = (40, 90, 40)
    for _ in range(max(20, w * h // 400)):
        x, y = int(rng.integers(0, w)), int(rng.integers(0, h))
        r = int(rng.integers(2, max(3, w // 10)))
        g = int(rng.integers(60, 170))
        cv2.circle(img, (x, y), r, (int(g * 0.4), g, int(g * 0.3)), -1)
    return img


def _bark(rng, w, h):
    img = np.empty((h, w, 3), np.uint8)
    img[:] = (90, 65, 45)
    for _ in range(max(10, w // 2)):
        x = int(rng.integers(0, w))
        v = int(rng.integers(40, 120))
        cv2.line(img, (x, 0), (x + int(rng.integers(-3, 4)), h), (v, int(v * 0.7), int(v * 0.5)), 1)
    return img


STYLES = {"wall": _wall, "floor": _floor, "ground": _ground, "building": _building,
          "foliage": _foliage, "bark": _bark}


def make_texture(style: str, seed: int, width: int, height: int) -> np.ndarray:
    """The texture as an RGB array ``(height, width, 3)`` uint8 (deterministic in its arguments)."""
    rng = np.random.default_rng([int(seed), sorted(STYLES).index(style), VERSION])
    return STYLES[style](rng, int(width), int(height))


def texture_file(style: str, seed: int, width: int, height: int) -> Path:
    """Path of the cached PNG of this texture, drawing it first if it is not in the cache."""
    path = cache_dir() / f"{style}_s{int(seed)}_{int(width)}x{int(height)}_v{VERSION}.png"
    if not _whole_png(path):
        rgb = make_texture(style, seed, width, height)
        fd, tmp = tempfile.mkstemp(suffix=".png", dir=path.parent)   # atomic: other processes may race
        os.close(fd)
        try:
            if not cv2.imwrite(tmp, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
                raise OSError(f"cannot write texture {tmp}")
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return path


def _whole_png(path: Path) -> bool:
    """Whether ``path`` is a PNG file from its signature to its end chunk: a cached texture cut short or
    overwritten is drawn again (PyBullet printed a line and rendered the surface without it)."""
    try:
        with open(path, "rb") as f:
            head = f.read(8)
            f.seek(max(f.seek(0, os.SEEK_END) - 12, 0))
            return head == b"\x89PNG\r\n\x1a\n" and f.read() == b"\0\0\0\0IEND\xaeB`\x82"
    except OSError:
        return False


# -- UV-mapped meshes ------------------------------------------------------------------------------
def prism_mesh(polygon, height: float, smooth: bool = False, cap: bool = True) -> dict:
    """A vertical prism over ``polygon`` ``(N, 2)`` (counter-clockwise, centred on the origin), from
    z = -height/2 to +height/2, as keyword arguments of ``createVisualShape(GEOM_MESH, ...)``.

    The sides carry one copy of the texture wrapped once around the perimeter (u = arc length /
    perimeter; v = 0 at the bottom edge, 1 at the top: pybullet's v = 1 is the image's first row), so a texture drawn
    for a surface of ``perimeter x height`` metres is not stretched. ``smooth`` gives radial normals
    (round objects), else each side is flat. The top cap (optional) maps the polygon's bounding box.
    """
    poly = np.asarray(polygon, float)
    n = len(poly)
    nxt = np.roll(poly, -1, axis=0)
    seg = np.hypot(*(nxt - poly).T)
    u0 = np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()
    h2 = height / 2.0
    verts, uvs, normals, idx = [], [], [], []
    for i in range(n):
        a, b = poly[i], nxt[i]
        if smooth:
            na, nb = a / np.hypot(*a), b / np.hypot(*b)
        else:
            d = (b - a) / seg[i]
            na = nb = np.array([d[1], -d[0]])                           # outward for a ccw polygon
        k = len(verts)
        verts += [[a[0], a[1], -h2], [b[0], b[1], -h2], [b[0], b[1], h2], [a[0], a[1], h2]]
        uvs += [[u0[i], 0.0], [u0[i + 1], 0.0], [u0[i + 1], 1.0], [u0[i], 1.0]]     # v = 1: the image's top row
        normals += [[na[0], na[1], 0.0], [nb[0], nb[1], 0.0], [nb[0], nb[1], 0.0], [na[0], na[1], 0.0]]
        idx += [k, k + 1, k + 2, k, k + 2, k + 3]
    if cap:
        lo, hi = poly.min(0), poly.max(0)
        k = len(verts)
        for p in poly:
            verts.append([p[0], p[1], h2])
            uvs.append(list((p - lo) / np.maximum(hi - lo, 1e-9)))
            normals.append([0.0, 0.0, 1.0])
        for i in range(1, n - 1):                                         # a fan (the polygon is convex)
            idx += [k, k + i, k + i + 1]
    return {"vertices": verts, "indices": idx, "uvs": uvs, "normals": normals}


def box_polygon(sx: float, sy: float) -> np.ndarray:
    return np.array([[-sx / 2, -sy / 2], [sx / 2, -sy / 2], [sx / 2, sy / 2], [-sx / 2, sy / 2]])


def circle_polygon(radius: float, segments: int = 24) -> np.ndarray:
    a = np.arange(segments) * 2 * np.pi / segments
    return radius * np.stack([np.cos(a), np.sin(a)], -1)
