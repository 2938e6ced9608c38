"""Simulated trainers (paper Sec. IV): prescriptive, proscriptive and a model of the human trainer."""
from __future__ import annotations

from typing import Literal

import numpy as np

from neurosim.errors import ShapeError
from neurosim.group import NO_LEARNING, Group, GroupParams
from neurosim.groups.angles import ACTION_SIGMA, encode
from neurosim.params import MAX_COUNT, MAX_SPAN, Field
from neurosim.registry import group_type
from neurosim.route import LapCounter, Route
from neurosim.wrap import wrap360

OBSERVE, CORRECT, SETTLE = 0, 1, 2


@group_type("teacher")
class Teacher(Group):
    """A simulated trainer guiding the robot along the device's route (paper Sec. IV, Fig. 4).

    Guiding heading: pure pursuit of the route point ``lookahead`` ahead (in arc length) of the
    robot's projection on the route, so a displaced robot is brought back; while the trainer
    *corrects* (the proscriptive trainer whenever it holds control, the human model's
    corrections) the point is ``correction_lookahead`` ahead instead (default ``lookahead``): a
    correction steers back more decisively than a demonstration drives along. ``action`` is that
    heading on N_Ac neurons (circular Gaussian of width ``sigma``), ``heading`` the heading in
    degrees, ``active`` 1 while the trainer holds control. ``strategy`` (read every tick):

    * ``prescriptive`` - a perfect guide that never looks at the robot: always active.
    * ``proscriptive`` - corrects only when the robot is too far: takes control when the distance
      to the route exceeds ``threshold`` and keeps it until the distance is below ``release``.
    * ``human_model`` - a model (not a measurement) of the paper's human with a joystick, who
      alternates precise demonstration (prescriptive phases) and observing-correcting
      (proscriptive phases):

      1. he first shows the route: a demonstration of ``first_demo_laps`` laps (progress along
         the route, measured from the robot's projections);
      2. then cycles of demonstration (``demo_ticks``) and observation (``observe_ticks``), or of
         observation then demonstration with ``demo_first`` false; or, with ``demo_segments`` =
         K > 0, by route position instead of ticks: each lap after the first demonstration is cut
         into K stretches of equal arc length, demonstrated and observed in turn (stretch k of the
         progress since the first demonstration, counted over all laps, is a demonstration when k
         is even with ``demo_first``, odd without). K odd makes a lap the complement of the one
         before: what he demonstrated on one lap he leaves to the robot on the next. (Tick cycles
         whose length is close to a lap's ticks demonstrate the same stretches on every lap, and
         the robot is never corrected there.);
      3. while observing he lets the robot act and reacts ``reaction_ticks`` (+ a uniform
         0..``reaction_jitter`` drawn from the group's rng) after the robot got farther than
         ``human_threshold`` (default ``threshold``) on straight parts, or ``bend_threshold``
         near bends (the route turns by more than ``bend_angle`` degrees within ``bend_window``
         of arc length). Near bends he also looks ahead: the distance counted there is the larger
         of the robot's and of the point it would reach in ``bend_anticipation`` updates going on
         as it moved since his last update (ticks, with ``every`` 1): a robot running straight
         into a sharp corner is seen to miss the turn before it has overshot (0: no anticipation).
         ``straight_anticipation`` does the same on the straight parts: a robot heading away from
         the route is taken over before it is ``human_threshold`` away;
      4. a correction lasts at least ``min_correction_ticks`` and until the robot is within
         ``release``; it then goes on as a short precise demonstration of ``settle_ticks`` along
         the route (steering with ``lookahead``) before he lets go and observes again;
      5. with ``final_demo_after`` = L, once the robot has made L laps of progress he only
         demonstrates, to the end of the training: he shows the route again when he judges the
         learning done ("the precision could have been further enhanced by longer guiding the
         robot even when the spatial learning had converged", paper Sec. V).

      A demonstration phase supersedes a correction under way; the observation count restarts
      after it.

    * ``person`` - a person at the live page (``neurosim live``, docs/live.md): active while he
      drives; he steers by ``turn`` in [-1, 1] (left positive), the commanded heading being the
      robot's heading + ``turn`` x ``person_turn``. His commands reach this group only through
      :meth:`command`, applied at a tick boundary and logged with its tick, so a replay repeats them.
    * ``none`` - no trainer: never active, and nothing is steered (``action`` and ``heading`` are
      0; the route is not even projected, so a test phase or a basin does not pay for a pursuit
      nobody follows).

    The outputs depend only on the device's ground truth (``pose()``, ``route()``) and this
    group's own state.
    """

    class Params(GroupParams):
        strategy: Literal["prescriptive", "proscriptive", "human_model", "person", "none"] = Field(
            "proscriptive", description="teaching strategy (read every tick)")
        size: int = Field(36, ge=1, le=MAX_COUNT, description="N_Ac: action neurons covering 360 degrees")
        sigma: float = Field(ACTION_SIGMA, gt=0, le=MAX_SPAN, description="width of the action code (degrees)")
        lookahead: float = Field(40.0, gt=0, le=MAX_SPAN,
                                 description="pure pursuit: arc length ahead of the projection")
        correction_lookahead: float | None = Field(None, gt=0, le=MAX_SPAN, description="pure pursuit while correcting "
                                                   "(proscriptive, human corrections; default lookahead)")
        threshold: float = Field(20.0, gt=0, le=MAX_SPAN, description="distance beyond which the trainer corrects")
        release: float | None = Field(None, ge=0, le=MAX_SPAN,
                                      description="distance below which he lets go (default threshold/4)")
        first_demo_laps: float = Field(0.0, ge=0, le=MAX_COUNT,
                                       description="human_model: laps of the first demonstration")
        final_demo_after: float | None = Field(None, ge=0, le=MAX_COUNT,
                                               description="human_model: after this many laps of "
                                                           "progress he only demonstrates (None: never)")
        demo_ticks: int = Field(200, ge=0, le=MAX_COUNT,
                                description="human_model: ticks of each later demonstration phase")
        observe_ticks: int = Field(400, ge=0, le=MAX_COUNT, description="human_model: ticks of each observation phase")
        demo_first: bool = Field(True, description="human_model: a cycle starts with its demonstration "
                                                   "(false: with its observation)")
        demo_segments: int = Field(0, ge=0, le=MAX_COUNT, description="human_model: K > 0 alternates demonstration and "
                                   "observation over K stretches of each lap (by route position; odd K: "
                                   "each lap the complement of the one before) instead of tick cycles")
        reaction_ticks: int = Field(5, ge=0, le=MAX_COUNT, description="human_model: reaction delay (ticks)")
        reaction_jitter: int = Field(3, ge=0, le=MAX_COUNT,
                                     description="human_model: extra random delay, 0..jitter ticks")
        human_threshold: float | None = Field(None, gt=0, le=MAX_SPAN, description="human_model: distance threshold on "
                                                                      "straight parts (default threshold)")
        bend_threshold: float = Field(10.0, gt=0, le=MAX_SPAN, description="human_model: distance threshold near bends")
        bend_angle: float = Field(30.0, ge=0, le=MAX_SPAN,
                                  description="human_model: a bend turns more than this (degrees)")
        bend_window: float = Field(40.0, gt=0, le=MAX_SPAN,
                                   description="human_model: arc length either side to look for a bend")
        bend_anticipation: float = Field(0.0, ge=0, le=MAX_COUNT,
                                         description="human_model: near bends, ticks ahead at which "
                                                     "he judges the robot's distance, extrapolating "
                                                                "its last movement (0: its distance now)")
        straight_anticipation: float = Field(0.0, ge=0, le=MAX_COUNT,
                                             description="human_model: the same on straight parts "
                                                         "(0: its distance now)")
        min_correction_ticks: int = Field(10, ge=0, le=MAX_COUNT,
                                          description="human_model: shortest correction (ticks)")
        settle_ticks: int = Field(0, ge=0, le=MAX_COUNT, description="human_model: guiding on along the route after a "
                                                       "correction (ticks)")
        person_turn: float = Field(15.0, gt=0, le=180, description="person: heading change (degrees from the "
                                                                   "robot's heading) of a full left/right")

    ports = {}
    outputs = ("action", "active", "heading")
    shape_params = ("size",)
    inert_params = {"learning": NO_LEARNING,
                    "reaction_jitter": "read when the next reaction delay is drawn, once the trainer has reacted"}

    def output_shapes(self, inputs):
        if self.device is None:
            raise ShapeError("a teacher needs the device whose route it teaches: give it `device: <name>`")
        return {"action": (self.p.size,), "active": (1,), "heading": (1,)}

    def reset(self, batch):
        super().reset(batch)
        route = self.device.route()
        if route is None:
            raise ShapeError(f"device {self.p.device!r} has no route for the teacher to follow")
        self._route = route if isinstance(route, Route) else Route(*route)
        self._person = (np.zeros(batch, dtype=bool), np.zeros(batch))   # not driving, straight on
        self._restart(self.p.strategy)

    def command(self, active: bool, turn: float = 0.0) -> None:
        """The person's command (strategy ``person``), read from the next update until the next command.

        Parameters
        ----------
        active : bool
            Whether the person drives (holds control); false hands control back to the robot.
        turn : float
            Steering in [-1, 1], positive to the left (counter-clockwise).
        """
        b = self.batch
        self._person = (np.full(b, bool(active)), np.full(b, float(np.clip(turn, -1.0, 1.0))))

    def _restart(self, strategy):
        b = self.batch
        self._strategy = strategy
        self._hold = np.zeros(b, dtype=bool)        # holding control (proscriptive)
        self._mode = np.full(b, OBSERVE)            # human: observing, correcting or settling
        self._far = np.zeros(b, dtype=int)          # consecutive ticks too far (human)
        self._since = np.zeros(b, dtype=int)        # ticks in the current correction / settling (human)
        self._t = np.zeros(b, dtype=int)            # ticks since the first demonstration ended (human)
        self._lap: LapCounter | None = None         # progress along the route (human's first demonstration)
        self._jitter = self._draw_jitter(b)         # the random part of the reaction delay (human)
        self._prev: np.ndarray | None = None        # the robot's position at the last update (human)

    def _draw_jitter(self, n):
        return self.rng.integers(0, self.p.reaction_jitter + 1, size=n)

    def _release(self):
        return self.p.threshold / 4.0 if self.p.release is None else self.p.release

    def _pursuit(self, xy, s, ahead):
        d = self._route.point_at(s + ahead) - xy
        tan = self._route.tangent_at(s)
        d = np.where((np.hypot(d[:, 0], d[:, 1]) < 1e-9)[:, None], tan, d)  # at an open route's end
        return wrap360(np.degrees(np.arctan2(d[:, 1], d[:, 0])))

    def _seen_distance(self, xy, dist, bend):
        """The distance the human judges: the larger of ``dist`` and the route distance of the point
        ``bend_anticipation`` (near bends) or ``straight_anticipation`` (elsewhere) ticks ahead,
        extrapolating the movement since the last update."""
        prev, self._prev = self._prev, xy.copy()
        ticks = np.where(bend, self.p.bend_anticipation, self.p.straight_anticipation)
        if prev is None or not (ticks > 0).any():
            return dist
        ahead, _ = self._route.project(xy + ticks[:, None] * (xy - prev))
        return np.where(ticks > 0, np.maximum(dist, ahead), dist)

    def _human(self, dist, s, xy):
        p = self.p
        if self._lap is None:
            self._lap = LapCounter(self._route, s=s)
        else:
            self._lap.advance(s)
        first = (self._lap.laps() < p.first_demo_laps) & (p.first_demo_laps > 0)   # (laps < 0 driving backwards)
        if p.demo_segments > 0:             # stretch k of the route progress since the first demonstration
            k = np.floor((self._lap.laps() - p.first_demo_laps) * p.demo_segments).astype(int)
            turn = (k % 2 == 0) if p.demo_first else (k % 2 == 1)
        else:
            t = np.where(first, 0, self._t)
            self._t = np.where(first, 0, self._t + 1)
            phase = t % max(p.demo_ticks + p.observe_ticks, 1)
            turn = (phase < p.demo_ticks) if p.demo_first else (phase >= p.observe_ticks)
        demo = first | turn
        if p.final_demo_after is not None:
            demo = demo | (self._lap.laps() >= p.final_demo_after)
        # a demonstration supersedes whatever was going on; the observation count restarts after it
        self._mode[demo], self._far[demo] = OBSERVE, 0
        # observing: react to a robot too far for longer than the reaction delay
        thr = p.threshold if p.human_threshold is None else p.human_threshold
        bend = self._route.turn_near(s, p.bend_window) > p.bend_angle
        limit = np.where(bend, p.bend_threshold, thr)
        seen = self._seen_distance(xy, dist, bend)
        self._far = np.where(~demo & (self._mode == OBSERVE) & (seen > limit), self._far + 1, 0)
        start = self._far > p.reaction_ticks + self._jitter
        if start.any():
            self._jitter[start] = self._draw_jitter(int(start.sum()))
            self._far[start] = 0
        self._since += 1
        self._since[start] = 0
        self._mode[start] = CORRECT
        # a correction ends once back on the route, then goes on as a short demonstration
        back = ~demo & (self._mode == CORRECT) & (self._since >= p.min_correction_ticks) & (dist < self._release())
        self._mode[back], self._since[back] = SETTLE, 0
        done = ~demo & (self._mode == SETTLE) & (self._since >= p.settle_ticks)
        self._mode[done] = OBSERVE
        self._correcting = ~demo & (self._mode == CORRECT)
        return demo | (self._mode != OBSERVE)

    def update(self, x):
        if self.p.strategy != self._strategy:
            self._restart(self.p.strategy)
        if self._strategy == "none":
            self.out.update(action=self.zeros((self.p.size,)), active=self.zeros((1,)), heading=self.zeros((1,)))
            return
        pose = np.asarray(self.device.pose(), dtype=float)
        xy = pose[:, :2]
        dist, s = self._route.project(xy)
        correcting = None
        if self._strategy == "prescriptive":
            active = np.ones(self.batch, dtype=bool)
        elif self._strategy == "person":
            active, turn = self._person
            heading = wrap360(pose[:, 2] + turn * self.p.person_turn)
            self.out.update(action=encode(heading, self.p.size, self.p.sigma),
                            active=active.astype(float)[:, None], heading=heading[:, None])
            return
        elif self._strategy == "proscriptive":
            self._hold = np.where(self._hold, dist >= self._release(), dist > self.p.threshold)
            active = correcting = self._hold
        else:
            active = self._human(dist, s, xy)
            correcting = self._correcting
        ahead = self.p.lookahead
        if self.p.correction_lookahead is not None and correcting is not None:
            ahead = np.where(correcting, self.p.correction_lookahead, ahead)
        heading = self._pursuit(xy, s, ahead)
        self.out.update(action=encode(heading, self.p.size, self.p.sigma),
                        active=active.astype(float)[:, None], heading=heading[:, None])
