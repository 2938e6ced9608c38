"""Render processes: some of a panorama's pinhole views rendered by other processes, in parallel.

PyBullet's software renderer (``ER_TINY_RENDERER``) holds the interpreter lock while it renders,
so threads cannot share the work; separate processes can. Each :class:`RenderPool` worker is a
process with its own headless physics client holding the same static world (the same bodies
built in the same order by :class:`~neurosim.devices.pybullet_robot.scene.Scene`, without the
robots, which no camera sees): given view matrices, it renders them exactly as the device does and
sends the RGBA images back. The same renderer on the same scene gives the same pixels, so the
panoramas do not depend on how many workers there are (``tests/devices/test_pybullet.py`` checks
it). The CPU time of a panorama is not smaller (a little larger: the images cross a pipe); the
wall time is, when a core is free.

Each worker is a fresh interpreter (``python -c`` running :func:`_worker` on a socket's descriptor,
no fork of a process holding a physics client, and unlike ``multiprocessing``'s ``spawn`` it does
not re-import the caller's main script) talking over a socket pair; it ends at :meth:`RenderPool.close`
or when that socket closes, i.e. with the process that started it.
"""
from __future__ import annotations

import os
import socket
import subprocess
import sys
from multiprocessing.connection import Connection
from pathlib import Path

import numpy as np

LIGHT = [0.4, 0.7, 1.0]          # the light direction of every view
WORKER_MAIN = ("import sys; from multiprocessing.connection import Connection; "
               "from neurosim.devices.pybullet_robot.render_pool import _worker; _worker(Connection(int(sys.argv[1])))")


def render_views(pb, cid: int, width: int, height: int, proj, views) -> list[np.ndarray]:
    """The ``(height, width, 4)`` uint8 RGBA images of the view matrices ``views``, seen through the
    projection matrix ``proj`` in the physics client ``cid``."""
    out = []
    for view in views:
        img = pb.getCameraImage(width, height, view, proj, renderer=pb.ER_TINY_RENDERER,
                                flags=pb.ER_NO_SEGMENTATION_MASK, shadow=0, lightDirection=LIGHT,
                                physicsClientId=cid)
        out.append(np.reshape(np.asarray(img[2], np.uint8), (height, width, 4)))
    return out


def _worker(conn) -> None:
    """A worker's loop: receive the world and build it, then answer ``(width, height, proj, views)``
    requests with the list of images until ``None`` (or the socket closes)."""
    import pybullet as pb

    from neurosim.devices.pybullet_robot.scene import Scene
    try:
        world = conn.recv()
    except EOFError:
        return
    cid = pb.connect(pb.DIRECT)
    try:
        Scene(pb, cid, world).build()
        conn.send("ready")
        while True:
            try:
                req = conn.recv()
            except EOFError:
                return
            if req is None:
                return
            conn.send(render_views(pb, cid, *req))
    finally:
        pb.disconnect(physicsClientId=cid)


class RenderPool:
    """``n`` worker processes rendering views of ``world`` (a
    :class:`~neurosim.devices.pybullet_robot.schema.World`)."""

    def __init__(self, world, n: int):
        self.conns, self.procs = [], []
        env = dict(os.environ)                          # the child imports this very neurosim
        root = str(Path(__file__).resolve().parents[3])
        env["PYTHONPATH"] = os.pathsep.join([root] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
        for _ in range(int(n)):
            mine, theirs = socket.socketpair()
            proc = subprocess.Popen([sys.executable, "-c", WORKER_MAIN, str(theirs.fileno())],
                                    pass_fds=[theirs.fileno()], env=env, stdin=subprocess.DEVNULL,
                                    stdout=subprocess.DEVNULL)
            theirs.close()
            conn = Connection(mine.detach())
            conn.send(world)
            self.conns.append(conn)
            self.procs.append(proc)
        for conn in self.conns:                          # the worlds are built, in parallel
            self._recv(conn)

    def __len__(self) -> int:
        return len(self.conns)

    def _recv(self, conn):
        try:
            return conn.recv()
        except EOFError:
            raise RuntimeError("a render worker process ended unexpectedly") from None

    def render(self, pb, cid: int, width: int, height: int, proj, views: list) -> list[np.ndarray]:
        """The images of ``views`` (view matrices): the first share rendered here, in ``cid``, while
        each worker renders one of the other shares; in the order of ``views``."""
        n = len(views)
        shares = len(self.conns) + 1
        bounds = [round(n * k / shares) for k in range(shares + 1)]   # contiguous shares, the first here
        busy = []
        for k, conn in enumerate(self.conns, start=1):
            part = views[bounds[k]:bounds[k + 1]]
            if part:
                conn.send((width, height, proj, part))
                busy.append(conn)
        images = render_views(pb, cid, width, height, proj, views[:bounds[1]])
        for conn in busy:
            images.extend(self._recv(conn))
        return images

    def close(self) -> None:
        for conn in self.conns:
            try:
                conn.send(None)
                conn.close()
            except (OSError, BrokenPipeError):
                pass
        for proc in self.procs:
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)
        self.conns, self.procs = [], []

