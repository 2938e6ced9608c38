"""The visual front-end of place recognition (paper Sec. II, Fig. 1).

"A visual system that focuses on points of interest and extracts small images in log-polar
coordinates (called local views)"; each local view is recognised as a landmark (the *what*) and
its azimuth, taken from a compass-referenced panorama, is coded on a population of neurons (the
*where*). This module has the camera, the points of interest and the local views;
:mod:`neurosim.groups.landmarks` the landmarks and the azimuth and elevation codes. The ``merge`` group then combines ``landmarks.activity`` (K, M) and
``azimuth_code.where`` (K, A) into the constellation a place cell learns.

Panorama convention (docs/CONTRIBUTING-internal.md): a panorama is ``(H, W)`` grey levels in
[0, 1]; column c looks at the relative azimuth ``(c + 0.5) * 360 / W - 180`` degrees
(counter-clockwise from the heading), row r at the elevation ``atan((H / 2 - r - 0.5) 2 pi / W)``
(square pixels at the horizon), and the panorama is a cylinder: column W - 1 touches column 0. Every group pads horizontally with wrap-around so that nothing depends on where the
cut is.
"""
from __future__ import annotations

import cv2
import numpy as np
from pydantic import field_validator, model_validator

from neurosim.errors import ShapeError
from neurosim.group import Group, GroupParams, Port
from neurosim.params import MAX_COUNT, MAX_PIXELS, Field
from neurosim.registry import group_type

#: Largest radius of a local view and sigma of a blur (pixels): the panorama is padded by about
#: radius + 3 smooth (log_polar_views) or 4 sigma2 (points_of_interest) pixels on every side, and a
#: padded image must stay within memory and OpenCV's MAX_PIXELS; views wider than that see nothing more.
MAX_VIEW = 1000.0
MAX_BLUR = 100.0


def port_shape_of(inputs: dict, port: str, ndim: int | None = None) -> tuple | None:
    """The shape delivered to ``port`` (None when not known yet, () when unconnected)."""
    shapes = inputs.get(port) or []
    if not shapes:
        return ()
    if shapes[0] is None:
        return None
    if ndim is not None and len(shapes[0]) != ndim:
        raise ShapeError(f"port {port!r} takes {ndim}-D per sample, got {tuple(shapes[0])}")
    return tuple(shapes[0])


def _wrap_pad(img: np.ndarray, pad: int) -> np.ndarray:
    """``img`` (H, W) as float32, extended by ``pad`` columns on each side taken round the cylinder."""
    return cv2.copyMakeBorder(np.asarray(img, np.float32), 0, 0, pad, pad, cv2.BORDER_WRAP)


@group_type("panorama_camera")
class PanoramaCamera(Group):
    """The robot's panoramic camera and compass (paper Fig. 1, input of the visual system).

    Reads ``device.observe()["panorama"]`` ``(B, H, W)`` grey levels in [0, 1] (a colour
    ``(B, H, W, 3)`` image is averaged to grey) and ``["heading"]`` ``(B,)`` compass degrees.
    The image size comes from ``width``/``height`` or, when they are omitted, from the shape of
    the device's declared ``panorama`` sensor (``Device.sensors()``). ``every`` defaults to that
    sensor's period (the camera's frame period, ``camera.every`` of a pybullet world file): the
    perception period is written once, in the world file, and the rest of the visual pathway
    follows the camera with ``every: <this group's name>``.

    Outputs ``image`` ``(H, W)`` and ``heading`` ``(1,)`` degrees.
    """

    class Params(GroupParams):
        width: int | None = Field(None, ge=1, le=MAX_PIXELS,
                                  description="panorama width W (default: the device's panorama sensor)")
        height: int | None = Field(None, ge=1, le=MAX_PIXELS,
                                   description="panorama height H (default: the device's panorama sensor)")
        every: int | str | None = Field(None, description="period in ticks (default: the period of the device's "
                                                       "panorama sensor, else 1)")

    ports = {}
    outputs = ("image", "heading")
    shape_params = ("width", "height")

    def __init__(self, name, params, rng, device=None, **kwargs):
        super().__init__(name, params, rng, device, **kwargs)
        if self.p.every is None:          # the camera's frame period, declared by the device
            sensor = self._sensor()
            self.p = self.p.model_copy(update={"every": sensor.every if sensor is not None else 1})

    def _sensor(self):
        if self.device is None:
            return None
        return self.device.sensors().get("panorama")

    def _size(self) -> tuple[int, int]:
        w, h = self.p.width, self.p.height
        if w is None or h is None:
            if self.device is None:
                raise ShapeError("panorama_camera needs a device (device: <name>) or width and height")
            sensor = self._sensor()
            if sensor is None:
                raise ShapeError(f"device {self.device.name!r} declares no 'panorama' sensor; "
                                 "give panorama_camera width and height")
            h, w = h or sensor.shape[0], w or sensor.shape[1]
        return int(h), int(w)

    def output_shapes(self, inputs):
        return {"image": self._size(), "heading": (1,)}

    def update(self, x):
        obs = self.device.observe()
        pano = np.array(obs["panorama"], dtype=np.float32)
        if pano.ndim == 4:
            pano = pano.mean(axis=-1)
        if pano.shape[1:] != self.shapes["image"]:
            raise ShapeError(f"the device's panorama is {pano.shape[1:]}, expected {self.shapes['image']}")
        self.out["image"] = pano
        self.out["heading"] = np.asarray(obs["heading"], dtype=float).reshape(self.batch, 1)


@group_type("points_of_interest")
class PointsOfInterest(Group):
    """Points of high curvature of a panorama, where the attention focuses (paper Sec. II, Fig. 1).

    "A visual system that focuses on points of interest": the gradient magnitude ``|S|`` of the
    image (Sobel, 3 x 3) is filtered by a difference of Gaussians,
    ``R = G_sigma1 * |S| - G_sigma2 * |S|``, which is largest at corners and ends of contours
    (the points of high curvature). The local maxima of R (3 x 3) then compete: the strongest is
    taken, every other within ``radius`` pixels of it is excluded, and so on for the ``n``
    strongest (distances wrap round the panorama's horizontal axis: it is a cylinder). Rows within
    ``margin`` of the top and bottom are ignored (``margin_top`` of the top, when given: it keeps
    the points to a band of elevations, e.g. below the top edges of far walls).

    Outputs (per sample, strongest first): ``points`` ``(n, 2)`` row and column (-1 where fewer
    points were found), ``strength`` ``(n,)`` R at the point (0 when missing), ``valid`` ``(n,)``
    1/0, ``columns`` ``(n,)`` the column alone (-1 when missing), for ``azimuth_code``, and
    ``rows`` ``(n,)`` the row alone (-1 when missing), for ``elevation_code``.
    """

    class Params(GroupParams):
        n: int = Field(20, ge=1, le=MAX_COUNT, description="number of points kept (the n strongest)")
        sigma1: float = Field(1.5, gt=0, le=MAX_BLUR, description="centre Gaussian of the DoG (pixels)")
        sigma2: float = Field(3.0, gt=0, le=MAX_BLUR, description="surround Gaussian of the DoG (pixels), > sigma1")
        radius: float = Field(10.0, ge=0, le=MAX_PIXELS, description="exclusion radius of the competition (pixels)")
        margin: int = Field(8, ge=0, le=MAX_PIXELS,
                            description="rows ignored at the top and at the bottom of the image")
        margin_top: int | None = Field(None, ge=0, le=MAX_PIXELS,
                                       description="rows ignored at the top (default: margin)")
        threshold: float = Field(0.0, description="minimum DoG response R of a point of interest")

        @model_validator(mode="after")
        def _sigmas(self):
            if self.sigma2 <= self.sigma1:
                raise ValueError(f"sigma2 ({self.sigma2}) must be larger than sigma1 ({self.sigma1})")
            return self

    ports = {"image": Port("input", doc="grey panorama (H, W)")}
    outputs = ("points", "strength", "valid", "columns", "rows")
    shape_params = ("n",)

    def output_shapes(self, inputs):
        img = port_shape_of(inputs, "image", ndim=2)
        if img is None:
            return None
        top = self._margin_top()
        if img[0] <= top + self.p.margin + 2:
            raise ShapeError(f"image height {img[0]} leaves no rows inside the margins {top} (top) and "
                             f"{self.p.margin} (bottom)")
        n = self.p.n
        return {"points": (n, 2), "strength": (n,), "valid": (n,), "columns": (n,), "rows": (n,)}

    def reset(self, batch):
        super().reset(batch)
        self._k3 = np.ones((3, 3), np.uint8)
        self.params_changed(frozenset(), 0)

    def params_changed(self, keys, tick):
        self._pad = int(np.ceil(4 * self.p.sigma2)) + 3  # > the DoG's reach plus the Sobel's and the 3x3

    def response(self, img: np.ndarray) -> np.ndarray:
        """The DoG of the gradient magnitude, R ``(H, W + 2 pad)`` on the wrap-padded image."""
        pad = _wrap_pad(img, self._pad)
        gx = cv2.Sobel(pad, cv2.CV_32F, 1, 0, ksize=3, borderType=cv2.BORDER_REFLECT)
        gy = cv2.Sobel(pad, cv2.CV_32F, 0, 1, ksize=3, borderType=cv2.BORDER_REFLECT)
        mag = cv2.magnitude(gx, gy)
        g1 = cv2.GaussianBlur(mag, (0, 0), self.p.sigma1, borderType=cv2.BORDER_REFLECT)
        return g1 - cv2.GaussianBlur(mag, (0, 0), self.p.sigma2, borderType=cv2.BORDER_REFLECT)

    def _margin_top(self) -> int:
        """Rows ignored at the top: ``margin_top``, else ``margin``."""
        return self.p.margin if self.p.margin_top is None else self.p.margin_top

    def select(self, resp: np.ndarray, width: int):
        """Rows, columns and strengths of the winners of the competition, strongest first."""
        P, m, top = self._pad, self.p.margin, self._margin_top()
        is_max = resp >= cv2.dilate(resp, self._k3)
        band = slice(top, resp.shape[0] - m)
        core = resp[band, P:P + width]
        r, c = np.nonzero(is_max[band, P:P + width] & (core > self.p.threshold))
        v = core[r, c]
        order = np.argsort(-v, kind="stable")
        r, c, v = r[order] + top, c[order], v[order]
        for k in (16 * self.p.n, len(v)):   # the greedy scan rarely needs more than the first 16 n
            picks = self._compete(r[:k], c[:k], width)
            if len(picks) == self.p.n or k >= len(v):
                break
        return r[picks], c[picks], v[picks]

    def _compete(self, r, c, width):
        """Greedy exclusion over candidates sorted strongest first: indices of the winners."""
        alive = np.ones(len(r), bool)
        picks, r2 = [], self.p.radius ** 2
        while len(picks) < self.p.n and alive.any():
            i = int(np.argmax(alive))           # the strongest point still competing
            picks.append(i)
            dc = np.abs(c - c[i])
            dc = np.minimum(dc, width - dc)     # the cylinder
            alive &= (r - r[i]) ** 2 + dc ** 2 > r2
            alive[i] = False
        return picks

    def update(self, x):
        img = x["image"]
        B, n, W = img.shape[0], self.p.n, img.shape[2]
        pts, strength, valid = np.full((B, n, 2), -1.0), np.zeros((B, n)), np.zeros((B, n))
        for b in range(B):
            r, c, v = self.select(self.response(img[b]), W)
            k = len(v)
            pts[b, :k, 0], pts[b, :k, 1], strength[b, :k], valid[b, :k] = r, c, v, 1.0
        self.out.update(points=pts, strength=strength, valid=valid, columns=pts[:, :, 1].copy(),
                        rows=pts[:, :, 0].copy())


@group_type("log_polar_views")
class LogPolarViews(Group):
    """Local views: small log-polar images centred on the points of interest (paper Sec. II, Fig. 1).

    "Extracts small images in log-polar coordinates (called local views)"; the log-polar mapping
    "provides some robustness to scale and rotation variation" (footnote 1): a rotation of the
    patch about its centre becomes a cyclic shift along theta, a change of scale a shift along rho.

    Around each point (row y, column x) the (optionally smoothed) panorama is sampled, bilinearly
    through one precomputed lookup table and ``cv2.remap``, at ``(y + r_i sin t_j, x + r_i cos t_j)``
    with ``r_i = inner (radius / inner) ** ((i + 0.5) / size_rho)`` (log-spaced rings) and
    ``t_j = j 360 / size_theta`` degrees (measured from +column towards +row). The panorama is
    padded horizontally with wrap-around first (it is a cylinder); above and below it the edge
    rows are repeated. Each view is normalised to zero mean and unit norm (a flat patch, or a
    point marked missing by a negative coordinate, gives zeros).

    Output ``views`` ``(N, size_rho * size_theta)``: view k reshaped ``(size_rho, size_theta)``
    has rho along rows and theta along columns.
    """

    class Params(GroupParams):
        size: int | list[int] = Field(16, description="rho x theta samples: a number for both, or [rho, theta]")
        radius: float = Field(12.0, gt=0, le=MAX_VIEW, description="outer radius of a local view (pixels)")
        inner: float = Field(1.0, gt=0, le=MAX_VIEW, description="inner radius of the log-polar rings (pixels)")
        smooth: float = Field(1.0, ge=0, le=MAX_BLUR, description="sigma of a Gaussian blur before sampling (0: none)")

        @field_validator("size")
        @classmethod
        def _size(cls, v):
            sizes = [v, v] if isinstance(v, int) else list(v)
            if len(sizes) != 2 or min(sizes) < 1:
                raise ValueError("size must be a positive number or a list [rho, theta] of two")
            if max(sizes) > MAX_PIXELS:
                raise ValueError(f"size must be at most {MAX_PIXELS} (OpenCV's image size limit)")
            return v

        @property
        def rho_theta(self) -> tuple[int, int]:
            return (self.size, self.size) if isinstance(self.size, int) else tuple(self.size)

    ports = {"image": Port("input", doc="grey panorama (H, W)"),
             "points": Port("input", doc="points of interest (N, 2) row/column, -1 when missing")}
    outputs = ("views",)
    shape_params = ("size",)

    def output_shapes(self, inputs):
        img, pts = port_shape_of(inputs, "image", ndim=2), port_shape_of(inputs, "points", ndim=2)
        if img is None or pts is None:
            return None
        if pts[1] != 2:
            raise ShapeError(f"points must be (N, 2) row/column, got {pts}")
        R, T = self.p.rho_theta
        return {"views": (pts[0], R * T)}

    def reset(self, batch):
        super().reset(batch)
        self.params_changed(frozenset(), 0)

    def params_changed(self, keys, tick):
        R, T = self.p.rho_theta
        rho = self.p.inner * (self.p.radius / self.p.inner) ** ((np.arange(R) + 0.5) / R)
        theta = np.radians(np.arange(T) * 360.0 / T)
        self._dx = (rho[:, None] * np.cos(theta)).astype(np.float32)   # (R, T) column offsets
        self._dy = (rho[:, None] * np.sin(theta)).astype(np.float32)   # (R, T) row offsets
        self._pad = int(np.ceil(self.p.radius + 3 * self.p.smooth)) + 2

    def sample(self, img: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """Raw log-polar samples ``(N, R * T)`` of ``img`` (H, W) around ``pts`` (N, 2)."""
        W, P = img.shape[1], self._pad
        pad = _wrap_pad(img, P)
        if self.p.smooth > 0:
            pad = cv2.GaussianBlur(pad, (0, 0), self.p.smooth, borderType=cv2.BORDER_REPLICATE)
        cols = np.mod(pts[:, 1], W).astype(np.float32)[:, None, None] + P
        rows = pts[:, 0].astype(np.float32)[:, None, None]
        N = len(pts)
        mapx = (cols + self._dx).reshape(N * self._dx.shape[0], -1)
        mapy = (rows + self._dy).reshape(mapx.shape)
        out = cv2.remap(pad, mapx, mapy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        return out.reshape(N, -1).astype(float)

    def update(self, x):
        img, pts = x["image"], x["points"]
        views = np.zeros((img.shape[0], *self.shapes["views"]))
        for b in range(img.shape[0]):
            ok = (pts[b, :, 0] >= 0) & (pts[b, :, 1] >= 0)
            if ok.any():
                views[b, ok] = self.sample(img[b], pts[b, ok])
        views -= views.mean(axis=-1, keepdims=True)
        norm = np.linalg.norm(views, axis=-1, keepdims=True)
        self.out["views"] = np.divide(views, norm, out=np.zeros_like(views), where=norm > 1e-9)
