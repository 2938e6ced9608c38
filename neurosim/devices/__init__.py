"""Devices: the worlds and robots that I/O groups talk to (arena2d, pybullet)."""
