"""A live session in the browser (``neurosim live``, ``neurosim run --serve``; docs/live.md).

The run goes on in the main thread exactly as ``neurosim run`` (:class:`neurosim.run.Run`, its
Ctrl-C and its saving); :class:`~neurosim.live.session.Session` sits between two of its ticks,
applies what the page asked for (commands, pauses, parameter edits), logs each with its tick,
and hands throttled frames to :class:`~neurosim.live.server.LiveServer`, an aiohttp server in a
thread of its own. ``neurosim replay RUN_DIR`` (:mod:`neurosim.live.replay`) reruns the log.
"""
