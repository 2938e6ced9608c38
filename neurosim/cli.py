"""The ``neurosim`` command line (docs/architecture.md §6).

A mistake in a file or an argument prints ``file:line:col: error: ...`` and exits with status 2;
Ctrl-C (or SIGTERM, or SIGHUP: the terminal closed) during a run saves what it has, says where, and
exits with status 130 (143, 129).
Output closed early (``neurosim schema | head``) ends quietly. See docs/reliability.md.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import threading
from pathlib import Path


from neurosim import __version__
from neurosim.errors import Loc, NetworkError
from neurosim.signals import stopping_signals

CLI = Loc("command line")


def _number(kind, low: float, what: str, high: float = math.inf, above: bool = False):
    """An argparse type: a finite ``kind`` (int or float) in [``low``, ``high``] (``above``: > ``low``).

    Parameters
    ----------
    kind : type
        ``int`` or ``float``.
    low, high : float
        The bounds (``high`` included; ``low`` included unless ``above``).
    what : str
        What is expected, for the message (``"an integer >= 0"``).
    above : bool
        Refuse ``low`` itself.
    """
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        # an int is exact: only its size is bounded (int64, the arrays' integers)
        finite = abs(value) <= INT64_MAX if kind is int else math.isfinite(value)
        if not finite or value < low or (above and value == low) or value > high:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return value
    parse.__name__ = what            # argparse names the type in some messages
    return parse


#: The largest integer an option takes (beyond, it fits neither numpy's integers nor a float).
INT64_MAX = 2 ** 63 - 1
#: The most ticks ``basin --steps`` and ``field --ticks`` run each start: beyond, a run would not end.
MAX_TICKS = 10 ** 6
#: The largest distance or offset, in world units: beyond, positions lose all precision (and go infinite).
MAX_DISTANCE = 1e12

COUNT = _number(int, 0, "an integer >= 0")
#: The most seeds ``sweep``/``experiment --seeds`` take: every task's network is loaded and hashed
#: before anything runs (about 3 ms a task), so 10**5 seeds is already minutes of silent setup per
#: grid point, and more would look like a hang.
MAX_SEEDS = 100_000
SEEDS = _number(int, 1, f"an integer in 1..{MAX_SEEDS}", high=MAX_SEEDS)
POSITIVE = _number(int, 1, "an integer >= 1")
TICKS = _number(int, 1, f"an integer in 1..{MAX_TICKS}", high=MAX_TICKS)
LAPS = _number(float, 0, "a finite number >= 0")
DISTANCE = _number(float, 0, f"a number > 0 and <= {MAX_DISTANCE:g}", high=MAX_DISTANCE, above=True)
PORT = _number(int, 0, "a port in 0..65535 (0: any free one)", high=65535)
RATE = _number(float, 0, "a rate > 0 and <= 1000 per second", high=1000, above=True)
SECONDS = _number(float, 0, "a number of seconds > 0 and <= 3600", high=3600, above=True)


def DISTANCES(text: str) -> list[float]:
    """An argparse type: comma-separated numbers > 0 and <= :data:`MAX_DISTANCE`."""
    try:
        return [DISTANCE(part) for part in text.split(",")]
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers > 0 and <= {MAX_DISTANCE:g}, "
                                         f"got {text!r}") from None


def SPEED(text: str) -> float | None:
    """An argparse type: ``'max'`` (None: as fast as possible) or a real-time factor > 0."""
    if text == "max":
        return None
    try:
        return _REAL_TIME(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected 'max' or a real-time factor > 0, got {text!r}") from None


_REAL_TIME = _number(float, 0, "a real-time factor > 0", above=True)


def PATH(text: str) -> str:
    """An argparse type: a file or directory name (an empty one would silently mean the default)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a path, got ''")
    return text


def HOST(text: str) -> str:
    """An argparse type: a host name or address to listen on (an empty one would mean every interface)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a host name or address (0.0.0.0 for every interface), got ''")
    host = text.strip()
    import socket

    # a host that does not resolve, or an address of another machine, would fail only when the
    # server binds, and be blamed on --port: try it here, on a free port
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (OSError, UnicodeError) as exc:
        raise argparse.ArgumentTypeError(f"cannot resolve {host!r}: {getattr(exc, 'strerror', None) or exc}") \
            from None
    error = None
    for family, kind, proto, _, addr in infos:
        try:
            with socket.socket(family, kind, proto) as sock:
                sock.bind(addr)
            return host
        except OSError as exc:
            error = exc
    raise argparse.ArgumentTypeError(f"cannot listen on {host!r}: {error.strerror if error else 'no address'}")


def SCHEDULER(text: str) -> str:
    """An argparse type: a Dask scheduler's address, ``tcp://HOST:PORT`` (an empty one would
    silently mean a local cluster)."""
    import re

    m = re.fullmatch(r"tcp://(\[[0-9A-Fa-f:.]+\]|[^\s/:\[\]@]+):(\d{1,5})", text.strip())
    if m is None or not 1 <= int(m.group(2)) <= 65535:
        raise argparse.ArgumentTypeError(f"expected tcp://HOST:PORT, got {text!r}")
    return text.strip()


def _size(text: str) -> int:
    """An argparse type: a memory size (``8G``), see :func:`neurosim.limits.parse_size`."""
    from neurosim.limits import parse_size
    try:
        return parse_size(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_network_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help="network file (YAML)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a key of the file, value parsed as YAML (repeatable)")
    p.add_argument("--world", type=PATH, help="replace the world file of the run's device")
    p.add_argument("--gui", action="store_true", help="open the simulator's window (pybullet)")


def _add_run_args(p: argparse.ArgumentParser) -> None:
    """What `run` and `live` both take: the network, and how long, from where and into where to run it."""
    _add_network_args(p)
    p.add_argument("--steps", type=COUNT, help="ticks to run (with phases: a cap on the total)")
    p.add_argument("--laps", type=LAPS, help="laps of the first (training) phase")
    p.add_argument("--seed", type=COUNT, help="override the network's seed")
    p.add_argument("--out", type=PATH, help="run directory (default runs/<name>-<time>); one run per directory")
    p.add_argument("--load", type=PATH, help="start from a weights.npz")


def load(args):
    """Load the network named on the command line, with --set, --world and --gui applied."""
    from neurosim.loader import load_network

    sets = list(args.sets)
    if getattr(args, "world", None) or getattr(args, "gui", False):
        spec = load_network(args.file, sets)
        dev = spec.run_device()
        if dev is None:
            raise NetworkError("--world/--gui need a network with a device", CLI)
        cls = spec.devices[dev][0]
        if args.gui and "gui" not in cls.Params.model_fields:
            raise NetworkError(f"device {dev!r} ({cls.type_name}) has no window to open", Loc("--gui"))
        if args.world:
            world = Path(args.world)
            if not world.exists():
                raise NetworkError(f"world file not found: {world}", CLI, key="--world")
            sets.append(f"devices.{dev}.file={json.dumps(str(world.resolve()))}")
        if args.gui:
            sets.append(f"devices.{dev}.gui=true")
    return load_network(args.file, sets)


def cmd_run(args) -> int:
    from neurosim.errors import DeviceStopped
    from neurosim.run import Run

    spec = load(args)
    live = getattr(args, "command", None) == "live"
    run = Run(spec, out=args.out, steps=args.steps, laps=args.laps, load=args.load, quiet=args.quiet or live,
              realtime=getattr(args, "realtime", None), seed=args.seed,
              record_sensors=getattr(args, "record_sensors", False), force=getattr(args, "force", False))
    try:
        if live or args.serve:
            from neurosim.live.main import serve

            serve(run, host=args.host, port=args.port, speed=args.speed if live else None,
                  paused=live and args.paused, stay=live, load=args.load, laps=args.laps, steps=args.steps)
            m = run.metrics_cache
        else:
            m = run.execute()
    except KeyboardInterrupt:
        print(f"\ninterrupted at tick {run.engine.t}: saved weights, record and metrics in {run.out}",
              file=sys.stderr)
        return 128 + (run.signum or signal.SIGINT)
    except DeviceStopped as exc:                # a device ended the run, or the network diverged
        print(f"{exc.message}; saved weights, record and metrics in {run.out}", file=sys.stderr)
        return 3
    except Exception:
        if run.status == "failed" and run.out is not None and (run.out / "metrics.json").exists():
            print(f"failed at tick {run.engine.t}: saved weights, record and metrics in {run.out} "
                  "(status: failed); the error follows", file=sys.stderr)
        raise
    finally:
        run.engine.close()                  # devices stop (a real robot gets a zero command)
    keys = [k for k in ("e_t", "e_p", "max_deviation", "max_deviation_widths", "places", "landmarks",
                        "teacher_active_fraction", "laps_trained", "laps_tested") if k in m]
    summary = ", ".join(f"{k} = {m[k]:.4g}" if isinstance(m[k], float) else f"{k} = {m[k]}" for k in keys)
    print(f"{spec.name}: {m['ticks']} ticks in {m['wall_s']:.2f} s ({m['ticks_per_s']} ticks/s)"
          + (f"; {summary}" if summary else ""))
    print(f"outputs in {run.out}/")
    return 0


def cmd_replay(args) -> int:
    from neurosim.live.replay import replay
    from neurosim.rundir import reading

    with reading(Path(args.run_dir)):            # a session still under way there is refused
        run, same = replay(args.run_dir, out=args.out, quiet=args.quiet)
    print(f"replayed {run.engine.t} ticks into {run.out}/: record.npz "
          + ("identical to the live session's" if same else "DIFFERS from the live session's" if same is False
             else "not compared: there is no live record.npz to compare it with (the session was killed "
                  "before it saved?)"))
    return 0 if same else 1


def _add_serve_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", type=PORT, default=8765, help="port of the live page (default 8765; 0: any free one)")
    p.add_argument("--host", type=HOST, default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only)")


def cmd_check(args) -> int:
    from neurosim.docs import describe_network
    from neurosim.run import Run

    spec = load(args)
    run = Run(spec, quiet=True)      # what `run` checks before its first tick: phases, snapshot, laps
    try:
        run.check_record_size()
        print(describe_network(spec, run.engine))
    finally:
        run.engine.close()
    return 0


def cmd_graph(args) -> int:
    from neurosim.graph import draw

    from neurosim.fileio import check_output

    out = Path(args.output)
    if out.suffix.lower() not in (".svg", ".png", ".dot"):
        raise NetworkError("the output must end in .svg, .png or .dot", CLI, key="-o")
    check_output(out, "-o")
    spec = load(args)
    draw(spec, out)
    print(f"wrote {out}")
    return 0


def cmd_groups(args) -> int:
    from neurosim.docs import describe_types

    print(describe_types(args.type))
    return 0


def cmd_schema(args) -> int:
    from neurosim.fileio import check_output, write_text
    from neurosim.schema import network_schema

    if args.output:
        check_output(args.output, "-o")
    text = json.dumps(network_schema(), indent=2)
    if args.output:
        write_text(args.output, text)
        print(f"wrote {args.output}")
    else:
        print(text)
    return 0


def values_for(fn, args) -> dict:
    """The parsed values ``fn`` takes (its keyword parameters), so that commands take values, not a namespace."""
    import inspect

    return {name: getattr(args, name) for name in inspect.signature(fn).parameters}


def cmd_basin(args) -> int:
    from neurosim.analysis.basin import basin_command
    from neurosim.rundir import reading

    for key, given in (("--jobs", args.jobs), ("--scheduler", args.scheduler)):
        if given and args.chunk is None:
            raise NetworkError("needs --chunk (without it the starts run here, in one batch)", CLI, key=key)
    with reading(Path(args.target)):             # a run still under way there is refused
        return basin_command(**values_for(basin_command, args))


def cmd_field(args) -> int:
    from neurosim.analysis.field import field_command
    from neurosim.rundir import reading

    with reading(Path(args.target)):             # a run still under way there is refused
        return field_command(**values_for(field_command, args))


def cmd_robot_sim(args) -> int:
    from neurosim.devices.ros2.sim import robot_sim_command

    return robot_sim_command(**values_for(robot_sim_command, args))


def cmd_experiment(args) -> int:
    from neurosim.experiment import teachers_command

    return teachers_command(**values_for(teachers_command, args))


def grid_arg(text: str) -> tuple[str, list]:
    """``--grid KEY=V1,V2,...``: the key and its values, read as YAML (``[1, 2],[3]`` gives two lists)."""
    from neurosim.yamlio import load_text

    key, eq, values = text.partition("=")
    if not eq or not key.strip():
        raise NetworkError(f"expected KEY=V1,V2,..., got {text!r}", Loc("--grid"), key=text)
    try:
        parsed = load_text(f"[{values}]", f"--grid {key.strip()}")
    except NetworkError as exc:
        raise NetworkError(exc.message, Loc("--grid"), key=key.strip()) from None
    return key.strip(), [_plain(v) for v in parsed]


def _plain(value):
    """A YAML value as plain Python (the loader's mappings and lists carry line numbers)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def shard_arg(text: str) -> tuple[int, int]:
    i, _, n = text.partition("/")
    try:
        return int(i), int(n)
    except ValueError:
        raise NetworkError(f"expected i/n (e.g. 2/4), got {text!r}", Loc("--shard")) from None


#: Ctrl-C stops a sweep's workers before they free their semaphores: multiprocessing's resource tracker
#: (a process of its own, which reads this from its environment) frees them, and need not warn about it.
TRACKER_QUIET = "ignore:resource_tracker:UserWarning:multiprocessing.resource_tracker"


def cmd_sweep(args) -> int:
    from neurosim.fileio import check_output
    from neurosim.sweep import sweep

    os.environ["PYTHONWARNINGS"] = ",".join(filter(None, (os.environ.get("PYTHONWARNINGS"), TRACKER_QUIET)))
    check_output(args.out, "--out", directory=True)
    grid = [grid_arg(g) for g in args.grid]
    worlds = [w for w in (args.worlds or "").split(",") if w]
    try:
        return sweep(args.file, grid, args.out, seeds=args.seeds, worlds=worlds, laps=args.laps, sets=args.sets,
                     rank_by=args.rank_by, descending=args.descending,
                     shard_of=shard_arg(args.shard) if args.shard else None, scheduler=args.scheduler,
                     workers=args.workers, shared=args.shared, quiet=args.quiet)
    except KeyboardInterrupt as exc:
        print(f"\ninterrupted: the finished tasks are in {args.out}; the same command runs the others",
              file=sys.stderr)
        return interrupted_status(exc)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="neurosim", description="Modular neural networks as YAML, stepped by a general engine.")
    ap.add_argument("--version", action="version", version=f"neurosim {__version__}")
    ap.add_argument("--max-memory", type=_size, metavar="SIZE",
                    help="refuse networks whose arrays would take more (e.g. 8G; default 4G or $NEUROSIM_MAX_MEMORY)")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="run a network into a run directory")
    _add_run_args(p)
    p.add_argument("--force", action="store_true", help="clear --out first if it holds an earlier run "
                   "(only that run's own files: a directory holding anything else is refused)")
    p.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=None,
                   help="pace ticks to wall-clock dt and count late ticks (default: on with a ros2 device)")
    p.add_argument("--record-sensors", action="store_true",
                   help="record what the devices give the network into sensors.npz (for the replay device)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--serve", action="store_true", help="show the run on the live page (docs/live.md)")
    _add_serve_args(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("live", help="a live session in the browser: watch, pause, edit, teach (docs/live.md)")
    _add_run_args(p)
    p.add_argument("--speed", type=SPEED, default=10.0, help="real-time factor to start at: 'max', 1 = real time, "
                                                  "0.5 = slower (default 10)")
    p.add_argument("--paused", action="store_true", help="start paused")
    _add_serve_args(p)
    p.set_defaults(func=cmd_run, quiet=True)

    p = sub.add_parser("replay", help="rerun a live session from its run directory, with no page")
    p.add_argument("run_dir", help="the run directory of a live session")
    p.add_argument("--out", type=PATH, help="where the replay goes (default RUN_DIR/replay)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("robot-sim", help="serve a simulated robot behind the rosbridge protocol (ROS 2)")
    p.add_argument("world", help="a pybullet (robots/worlds/room_*.yaml) or arena2d world file")
    p.add_argument("--port", type=PORT, default=9090, help="websocket port (default 9090, rosbridge's)")
    p.add_argument("--host", type=HOST, default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    p.add_argument("--rate", type=RATE, default=20.0, help="simulation steps (odometry, imu) per second")
    p.add_argument("--camera-rate", type=RATE, default=5.0, help="camera frames per second")
    p.add_argument("--cmd-timeout", type=SECONDS, default=0.5, help="s without /cmd_vel before the robot stops")
    p.set_defaults(func=cmd_robot_sim)

    p = sub.add_parser("check", help="validate a network and print its groups, links and order")
    _add_network_args(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("graph", help="draw the network (svg, png or dot)")
    _add_network_args(p)
    p.add_argument("-o", "--output", type=PATH, required=True, help="net.svg, net.png or net.dot")
    p.set_defaults(func=cmd_graph)

    p = sub.add_parser("groups", help="list the registered group types with their parameters")
    p.add_argument("type", nargs="?", help="one type, in detail")
    p.set_defaults(func=cmd_groups)

    p = sub.add_parser("schema", help="print a JSON Schema of network files")
    p.add_argument("-o", "--output", type=PATH, help="write to this file")
    p.set_defaults(func=cmd_schema)

    p = sub.add_parser("basin", help="attractors and basins of a learned network")
    p.add_argument("target", help="a run directory, or a network file with --load")
    p.add_argument("--load", type=PATH, help="weights.npz (with a network file)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--world", type=PATH, help="replace the world file of the run's device")
    p.add_argument("--gui", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--grid", type=POSITIVE, default=None, help="starts per side of the grid (default: run.basin)")
    p.add_argument("--headings", type=POSITIVE, default=None, help="headings per grid point (default: run.basin)")
    p.add_argument("--steps", type=TICKS, default=None, help="ticks each start is run (default: run.basin)")
    p.add_argument("--extend", type=COUNT, default=None, help="while a start is unsettled, run on by a window, at "
                   "most this many times (default: run.basin, 0)")
    p.add_argument("--out", type=PATH, help="where basin.json/basin.png go (default: the run directory)")
    p.add_argument("--chunk", type=POSITIVE, help="evaluate the starts as Dask tasks of this many starts each")
    p.add_argument("--scheduler", type=SCHEDULER, metavar="tcp://HOST:PORT", help="with --chunk: a running Dask scheduler "
                                                                  "(default: a local cluster)")
    p.add_argument("--jobs", type=POSITIVE, help="with --chunk: local worker processes (default: one per core)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_basin)

    p = sub.add_parser("field", help="where a learned network steers a robot put beside its route")
    p.add_argument("target", help="a run directory, or a network file with --load")
    p.add_argument("--load", type=PATH, help="weights.npz (with a network file)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--world", type=PATH, help="replace the world file of the run's device")
    p.add_argument("--spacing", type=DISTANCE, help="arc length between starts along the route "
                   "(default: 1/40 of the route)")
    p.add_argument("--offsets", type=DISTANCES, metavar="D1,D2,...", help="distances from the route, each "
                   "side (default: 1/200, 1/100 and 1/50 of the route's length)")
    p.add_argument("--ticks", type=TICKS, default=10, help="ticks run from each start (default: 10)")
    p.add_argument("--out", type=PATH, help="where field.json/field.png go (default: the run directory)")
    p.set_defaults(func=cmd_field)

    p = sub.add_parser("sweep", help="runs over a grid of values, seeds and worlds (on a Dask cluster)")
    p.add_argument("file", help="network file (YAML)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...",
                   help="a key --set accepts and its values, read as YAML (repeatable: the cartesian product)")
    p.add_argument("--seeds", type=SEEDS, default=1, help="seeds per grid point: the file's seed and the next ones")
    p.add_argument("--worlds", metavar="F1,F2,...", help="world files for the run's device (default: its own)")
    p.add_argument("--laps", type=LAPS, help="training laps (the first phase's)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a key in every task (repeatable)")
    p.add_argument("--rank-by", help="metric that orders results.md and the figures (default: e_t)")
    p.add_argument("--descending", action="store_true", help="rank the largest first")
    p.add_argument("--shard", metavar="i/n", help="run only the i-th of n deterministic shares of the tasks")
    p.add_argument("--scheduler", type=SCHEDULER, metavar="tcp://HOST:PORT", help="a running Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=POSITIVE, help="local worker processes (default: one per core)")
    p.add_argument("--shared", action="store_true",
                   help="workers write the run directories into --out themselves (a disk they all share)")
    p.add_argument("--out", type=PATH, required=True, help="output directory (a rerun skips its complete tasks)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("experiment", help="experiments over seeds (teachers: the paper's Fig. 4)")
    esub = p.add_subparsers(dest="experiment", required=True, metavar="EXPERIMENT")
    e = esub.add_parser("teachers", help="train with each teaching strategy, test, and analyse basins")
    e.add_argument("file", help="network file")
    e.add_argument("--world", type=PATH, help="replace the world file")
    e.add_argument("--seeds", type=SEEDS, default=10)
    e.add_argument("--laps", type=LAPS, default=None, help="training laps")
    e.add_argument("--strategies", default="prescriptive,proscriptive,human_model")
    e.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    e.add_argument("--jobs", type=POSITIVE, default=None, help="local worker processes (default: one per core)")
    e.add_argument("--scheduler", type=SCHEDULER, metavar="tcp://HOST:PORT", help="a running Dask scheduler (default: a local cluster)")
    e.add_argument("--out", type=PATH, required=True, help="output directory")
    e.add_argument("--quiet", action="store_true")
    e.add_argument("--basin-grid", type=POSITIVE, help="basin starts per side (default: the file's run.basin)")
    e.add_argument("--basin-headings", type=POSITIVE, help="basin headings per start (default: run.basin)")
    e.add_argument("--basin-steps", type=TICKS, help="basin ticks per start (default: run.basin)")
    e.add_argument("--basin-extend", type=COUNT, help="run unsettled starts on by a window, at most this many "
                   "times (default: run.basin)")
    e.set_defaults(func=cmd_experiment)
    return ap


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl-C raises ``KeyboardInterrupt`` (every handler of one stops
    on both); ``signum`` is the signal."""

    def __init__(self, signum: int = signal.SIGTERM):
        super().__init__(signum)
        self.signum = signum


def _on_sigterm(signum, frame):
    raise Terminated(signum)


def interrupted_status(exc: KeyboardInterrupt) -> int:
    """128 + the signal: 143 for SIGTERM, 129 for SIGHUP, 130 for Ctrl-C."""
    return 128 + (exc.signum if isinstance(exc, Terminated) else signal.SIGINT)


def _import_quietly(in_main: bool) -> None:
    """Import what every command needs with SIGINT, SIGTERM and SIGHUP held back, then let them in.

    A KeyboardInterrupt raised inside an import can surface as an ImportError traceback (numpy's
    does); held back, the signal arrives once the imports are done, as a plain KeyboardInterrupt.
    """
    sigs = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    if in_main:
        signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        import numpy  # noqa: F401
        from neurosim import registry
        import neurosim.run  # noqa: F401  (the engine, the loader, numpy, pydantic, tqdm)
        registry.load_builtins()                      # every group, link and device module (pybullet ...)
    finally:
        if in_main:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, sigs)


def _drop_stdout() -> None:
    """Send what is left for stdout to /dev/null when it cannot be written: Python's last flush must not fail."""
    try:
        sys.stdout.flush()
    except OSError:
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass


def _open_closed_streams() -> None:
    """Put /dev/null on a standard stream the command was started without (``neurosim run ... >&-``):
    Python leaves ``sys.stdout`` None (a flush would fail), and the file descriptor would be reused by
    the next file opened (a run's file, which a library printing to descriptor 1 would then write into)."""
    for fd, name in ((0, "stdin"), (1, "stdout"), (2, "stderr")):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)       # the lowest free descriptor: fd itself
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
            if getattr(sys, name) is None:
                setattr(sys, name, open(fd, "r" if fd == 0 else "w", closefd=False))


def main(argv=None) -> int:
    """Run a command; SIGTERM and SIGHUP are Ctrl-C; a closed output (``| head``) ends quietly with status 141."""
    _open_closed_streams()
    args = build_parser().parse_args(argv)
    if args.max_memory:
        from neurosim.limits import ENV
        os.environ[ENV] = str(args.max_memory)
    in_main = threading.current_thread() is threading.main_thread()
    previous = ({sig: signal.signal(sig, _on_sigterm) for sig in stopping_signals() if sig != signal.SIGINT}
                if in_main else {})                   # SIGINT: Python's own KeyboardInterrupt
    try:
        _import_quietly(in_main)
        status = args.func(args)
        sys.stdout.flush()             # a full output (> /dev/full) fails here, not in Python's last flush
        return status
    except NetworkError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print("\ninterrupted", file=sys.stderr)
        return interrupted_status(exc)
    except BrokenPipeError:
        _drop_stdout()
        return 141
    except OSError as exc:             # a full disk, a file that cannot be written: what and where
        print(f"neurosim: error: {exc}", file=sys.stderr)
        _drop_stdout()
        return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


if __name__ == "__main__":
    sys.exit(main())
