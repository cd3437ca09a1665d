"""The follow loop: scan pair → legs → z → track → command → drive, repeated.

One cycle (:func:`run_loop`): two sweeps (the next match's chaos numbers
made meanwhile, :func:`prefilled`), extraction and matching
(:func:`estimate_cycle`), the fixes fused into the track
(:class:`hll.hypotheses.Hypotheses`, or :func:`hll.tracking.track_scans`
with ``follow.hypotheses`` 1), the command
(:func:`hll.follow.follow_track`), checked against what the pair saw
(:func:`hll.avoid.safe_command`), a record (:class:`CycleRecord`,
written by :class:`hll.recording.Recorder`) and the move.

Every exit path stops the motors: the loop body runs inside ``try`` /
``finally`` with ``platform.stop()`` and ``platform.close()``; SIGTERM and
SIGHUP are turned into an exception while the loop runs; a second Ctrl-C during the
shutdown only stops the motors again.

Names of :mod:`hll.tracking`, :mod:`hll.follow`, :mod:`hll.recording`
and :mod:`hll.summary` that callers import from here (``track_scans``,
``Recorder``, ``summarize``, ...) are re-exported.
"""

from __future__ import annotations

import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Dict, Iterator, List, Optional, Tuple

import numpy as np

from hll._rng import UNSET, resolve_rng
from hll.avoid import obstacle_points, safe_command
from hll.config import DEFAULT, Config
from hll.follow import follow_track, scan_sector, search_aim
from hll.hypotheses import Hypotheses
from hll.pipeline import LegExtraction, extract_legs, match_legs
from hll.platform import Platform, describe
from hll.recording import Recorder
from hll.scan import Scan
from hll.summary import TRACK_OK_M, cycle_line, print_summary, summarize
from hll.tracking import (
    PersonTracker,
    cluster_fix,
    expected_legs,
    fix_sigma,
    leg_position,
    pattern_position,
    sensor_pose,
    to_robot,
    track_scans,
    z_velocity,
)

if TYPE_CHECKING:
    from hll.match import Localization

__all__ = [
    "TRACK_OK_M",
    "CycleRecord",
    "CycleView",
    "PersonTracker",
    "Recorder",
    "RunResult",
    "Terminated",
    "chaos_numbers",
    "cluster_fix",
    "estimate_cycle",
    "fix_sigma",
    "leg_position",
    "motors_safe",
    "pattern_position",
    "prefilled",
    "print_summary",
    "random_source",
    "run_loop",
    "scan_sector",
    "search_aim",
    "summarize",
    "sweep_period",
    "sweeps_duration",
    "track_scans",
    "z_velocity",
]


class Terminated(Exception):
    """Raised in the loop when the process receives SIGTERM."""


@dataclass
class CycleRecord:
    """What one cycle saw, estimated and did (all SI, world frame unless said).

    ``pose`` is the robot's (its rotation centre); ``legs_robot`` and
    ``near_robot`` are in the frame of the scans, the sonar's
    (:func:`hll.tracking.sensor_pose`; the robot's own with the default
    ``FollowConfig.sonar_mount``).
    """

    cycle: int
    time: float
    pose: List[float]
    status: str
    pattern_reference: Optional[str]
    pattern_current: Optional[str]
    z: List[Optional[float]]
    nfev: int
    legs_robot: Optional[List[float]]
    track: Optional[List[float]]
    track_cov: Optional[List[List[float]]]
    command: List[float]
    person_truth: Optional[List[float]]
    near_robot: Optional[List[float]]
    gate: float
    t_extract: float
    t_match: float
    t_acquire: float
    t_sweeps: float
    person_state: str = ""
    fix_sources: List[str] = field(default_factory=list)
    pose_truth: Optional[List[float]] = None

    def to_json(self) -> Dict[str, Any]:
        return self.__dict__.copy()


@dataclass(frozen=True)
class CycleView:
    """One cycle as :func:`run_loop` hands it to an ``observer``.

    Attributes
    ----------
    record : CycleRecord
        The cycle's record (as recorded).
    ref, cur : Scan
        The reference and current sweeps (the sonar's frame).
    er, ec : LegExtraction
        Their extractions (clusters, SCE's verdicts, leg patterns).
    mount : (float, float)
        Where the sonar stands on the robot (``FollowConfig.sonar_mount``):
        the sonar's frame is the robot's moved by it.
    """

    record: CycleRecord
    ref: Scan
    cur: Scan
    er: LegExtraction
    ec: LegExtraction
    mount: Tuple[float, float] = (0.0, 0.0)

    @property
    def pose(self) -> List[float]:
        """The robot's pose ``[x, y, theta]`` (world frame) during the two sweeps."""
        return self.record.pose


@dataclass
class RunResult:
    """The outcome of a run."""

    cycles: List[CycleRecord] = field(default_factory=list)
    reason: str = ""
    truth_path: List[List[float]] = field(default_factory=list)


def _num(v) -> Optional[float]:
    v = float(v)
    return v if np.isfinite(v) else None


def random_source(method: str, seed: Optional[int], config: Optional[Config] = None) -> Any:
    """One random source for a whole run: FOChSRandom for ``cednlgsa``, else MT19937.

    Kept across cycles, so the chaotic system's transient is paid once and a
    run is reproduced by replaying its cycles in order with the same seed.
    The chaotic source is built with ``config.chaos`` (default
    :data:`hll.config.DEFAULT`).
    """
    if method == "cednlgsa":
        from hll.chaos import FOChSRandom

        return FOChSRandom(seed=seed, config=(config or DEFAULT).chaos)
    return np.random.Generator(np.random.MT19937(seed))


def estimate_cycle(
    ref: Scan,
    cur: Scan,
    *,
    method: str,
    seed: Optional[int],
    near_robot,
    config: Config,
    rng: Any = None,
    gate: float = 0.5,
) -> Tuple[Localization, LegExtraction, LegExtraction, float, float]:
    """Extraction and matching of one scan pair, timed separately.

    Returns ``(localization, reference_extraction, current_extraction,
    t_extract, t_match)``.
    """
    t0 = time.perf_counter()
    er, ec = extract_legs(ref, cur, near=near_robot, gate=gate, config=config)
    t1 = time.perf_counter()
    loc = match_legs(er, ec, method=method, seed=seed, config=config, rng=rng)
    return loc, er, ec, t1 - t0, time.perf_counter() - t1


def chaos_numbers(config: Config) -> int:
    """Y1 numbers one 1000-FE CEDNLGSA match draws: P x S x 3 per generation."""
    c = config.optimize.dnlgsa  # CEDNLGSA runs DNLGSA's settings on the chaotic streams
    return c.pop_size * (c.pop_size // c.n_groups) * 3 * (config.match.max_fev // c.pop_size)


@contextmanager
def prefilled(rng: Any, config: Config, method: str) -> Iterator[None]:
    """Compute the next match's chaotic numbers in a thread while the body runs.

    CEDNLGSA's cost is the FOChS generator (about 30 000 Grünwald-Letnikov
    steps per match); the sweeps take seconds of waiting for
    the servo and the echoes, so :meth:`hll.chaos.FOChSRandom.prefill` runs
    meanwhile and the match draws ready numbers.  The numbers are the same
    bit for bit.  The thread is joined on the way out, whatever happens; an
    error in it is raised after the body.
    """
    if method != "cednlgsa" or not hasattr(rng, "prefill"):
        yield
        return
    import threading

    failure: List[BaseException] = []

    def work() -> None:
        try:
            rng.prefill(chaos_numbers(config), stream=0)
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread
            failure.append(exc)

    th = threading.Thread(target=work, name="hll-chaos-prefill", daemon=True)
    th.start()
    try:
        yield
    finally:
        th.join()
    if failure:
        raise failure[0]


@contextmanager
def motors_safe(platform: Platform) -> Iterator[None]:
    """Stop the motors on every way out; SIGTERM and SIGHUP raise :class:`Terminated` inside.

    SIGHUP is what a dropped SSH session sends: its default action ends the
    process at once, with no ``finally`` run, leaving the motors at their
    last command (and under pigpio the daemon keeps driving them).  During
    the shutdown a further SIGINT, SIGTERM or SIGHUP stops the motors again
    and is otherwise ignored, so a second Ctrl-C cannot interrupt the stop.
    """
    names = ("SIGTERM", "SIGHUP")
    signums = [getattr(signal, n) for n in names if hasattr(signal, n)]
    main_thread = bool(signums) and _is_main_thread()
    old: Dict[Any, Any] = {}
    if main_thread:

        def on_term(signum, frame):
            raise Terminated(signal.Signals(signum).name)

        for s in signums:
            old[s] = signal.signal(s, on_term)
    try:
        yield
    finally:
        if main_thread:

            def again(signum, frame):
                platform.stop()

            old[signal.SIGINT] = signal.signal(signal.SIGINT, again)
            for s in signums:
                signal.signal(s, again)
        try:
            platform.stop()
        finally:
            try:
                platform.close()
            finally:
                for s, handler in old.items():
                    if handler is not None:  # None: set outside Python, cannot be restored
                        signal.signal(s, handler)


def _is_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def run_loop(
    platform: Platform,
    *,
    cycles: Optional[int] = None,
    duration: Optional[float] = None,
    method: str = "cednlgsa",
    rng: Any = UNSET,
    seed: Any = UNSET,
    config: Optional[Config] = None,
    record: Optional[str] = None,
    log: Callable[[str], None] = print,
    velocity_source: str = "positions",
    status: Callable[[str], None] = lambda text: None,
    fix_source: Optional[Callable[..., List[tuple]]] = None,
    observer: Optional[Callable[[CycleView], None]] = None,
) -> RunResult:
    """Follow the person until ``cycles`` or ``duration`` (platform time) run out.

    Parameters
    ----------
    platform : Platform
        The robot (closed on return, whatever happens).
    cycles, duration : optional
        Stop after this many cycles or this much time (s); at least one.
    method : str
        Scan-matching optimizer.
    rng : int or None, default 0
        Seed of the run's one random source (:func:`random_source`); None
        is not reproducible.
    seed : int or None
        Alias of ``rng`` (give one of them).
    config : Config, optional
    record : str, optional
        Directory to record into (see :class:`Recorder`).
    log : callable
        Receives one line per cycle.
    status : callable
        Receives what the loop is doing now ("cycle 3: sweep 2/2", ...), for
        a live display (:class:`hll.run.StatusLine`).
    fix_source : callable, optional
        ``(tracker, pose, (ref_extraction, cur_extraction), config) -> fixes``
        that fuses the cycle's fixes into the tracker (default: a
        :class:`hll.hypotheses.Hypotheses` of this run with
        ``follow.hypotheses`` > 1, else :func:`track_scans`); experiments
        swap in an oracle (:mod:`hll.experiments.follow_oracle`).
    velocity_source : str
        ``"positions"`` (default): the tracker sees only the dated leg
        positions (:func:`track_scans`), two per cycle, and its velocity comes
        from them; ``"z"``: the velocity from the matched z
        (:func:`z_velocity`) is fused as well.
    observer : callable, optional
        Called once per cycle, after the record is written, with a
        :class:`CycleView`; it runs on the loop's thread, so it should only
        hand the view on (:class:`hll.viz.publisher.VizPublisher` queues it).

    Returns
    -------
    RunResult
        ``reason`` is ``"cycles"``, ``"duration"``, ``"lost"`` (the person not
        found again in a search of ``follow.search_s`` s), ``"interrupted"`` or
        ``"terminated"``; an exception from the platform (a lost sensor)
        propagates after the motors have stopped.
    """
    if cycles is None and duration is None:
        raise ValueError("give cycles or duration")
    if velocity_source not in ("positions", "z"):
        raise ValueError(f"velocity_source must be 'positions' or 'z', got {velocity_source!r}")
    seed = resolve_rng(rng, seed, default=0)
    cfg = config or DEFAULT
    if fix_source is None:
        fix_source = Hypotheses() if cfg.follow.hypotheses > 1 else track_scans
    tracker = PersonTracker(cfg.follow)
    rng = random_source(method, seed, cfg)
    result = RunResult()
    rec = None
    if record:
        meta = {"platform": describe(platform), "method": method, "seed": seed}
        if any(cfg.follow.sonar_mount):
            meta["sonar_mount"] = list(cfg.follow.sonar_mount)
        rec = Recorder(record, meta)
    t_start = None
    try:
        with motors_safe(platform):
            k = 0
            while True:
                if cycles is not None and k >= cycles:
                    result.reason = "cycles"
                    break
                ta = time.perf_counter()
                with prefilled(rng, cfg, method):  # chaos numbers made while the servo sweeps
                    status(f"cycle {k + 1}: sweep 1/2")
                    sector = scan_sector(tracker, platform, cfg)
                    ref = _sweep(platform, sector)
                    status(f"cycle {k + 1}: sweep 2/2")
                    if not cfg.follow.pair_sector:  # each sweep centred on its own prediction
                        sector = scan_sector(tracker, platform, cfg)
                    cur = _sweep(platform, sector)
                status(f"cycle {k + 1}: legs and matching")
                t_acq = time.perf_counter() - ta
                t_now = cur.timestamp
                t_start = ref.timestamp if t_start is None else t_start
                pose = platform.pose()
                sonar = sensor_pose(pose, cfg.follow.sonar_mount)  # the scans' frame
                # where the legs should be mid-pair
                near, gate = expected_legs(tracker, sonar, 0.5 * (ref.timestamp + t_now), cfg)
                loc, er, ec, t_ex, t_m = estimate_cycle(
                    ref,
                    cur,
                    method=method,
                    seed=None,
                    near_robot=near,
                    config=cfg,
                    rng=rng,
                    gate=gate,
                )
                fixes = fix_source(tracker, sonar, (er, ec), cfg)
                vel_z = z_velocity(loc, er, ec, sonar, cfg) if velocity_source == "z" else None
                if vel_z is not None and tracker.position is not None and ec.target is not None:
                    tracker.update(ec.scan.time_of(ec.target.indices), None, vel_z)
                if not fixes:
                    tracker.miss(t_now)
                legs_robot = None if not fixes else to_robot(sonar, fixes[-1][1]).tolist()
                truth = platform.person_truth()
                # aim at the middle of the next reference sweep: in range through the pair
                lead = 0.5 * sweep_period(ref, cur)
                v, w = follow_track(tracker, pose, platform.now, lead, bool(fixes), cfg.follow)
                if cfg.follow.avoid:
                    obstacles = obstacle_points((ref, cur), tracker, pose, cfg)
                    v, w = safe_command(v, w, obstacles, cfg.follow)
                track, track_cov = tracker.position, tracker.position_cov
                r = CycleRecord(
                    cycle=k,
                    time=t_now,
                    pose=list(pose),
                    status=loc.status,
                    pattern_reference=er.pattern,
                    pattern_current=ec.pattern,
                    z=[_num(q) for q in loc.z],
                    nfev=loc.nfev,
                    legs_robot=legs_robot,
                    track=None if track is None else track.tolist(),
                    track_cov=None if track_cov is None else track_cov.tolist(),
                    command=[v, w],
                    person_truth=None if truth is None else truth.tolist(),
                    near_robot=None if near is None else np.asarray(near).tolist(),
                    gate=gate,
                    t_extract=t_ex,
                    t_match=t_m,
                    t_acquire=t_acq,
                    t_sweeps=sweeps_duration(ref, cur, t_acq),
                    person_state=tracker.state,
                    fix_sources=[f[2] for f in fixes],
                    pose_truth=_pose_list(platform.pose_truth()),
                )
                result.cycles.append(r)
                if rec is not None:
                    rec.write(r, ref, cur)
                if observer is not None:
                    observer(CycleView(r, ref, cur, er, ec, cfg.follow.sonar_mount))
                if truth is not None:
                    result.truth_path.append(truth.tolist())
                log(cycle_line(r, cycles))
                if tracker.lost:
                    platform.stop()
                    result.reason = "lost"
                    log(f"person not found in a {cfg.follow.search_s:g} s search: motors stopped")
                    break
                if duration is not None and t_now - t_start >= duration:
                    result.reason = "duration"
                    break
                status(f"cycle {k + 1}: driving v={v:+.2f} m/s w={w:+.2f} rad/s")
                platform.drive(v, w, cfg.follow.move_s)
                if truth is not None:
                    after = platform.person_truth()
                    if after is not None:
                        result.truth_path.append(after.tolist())
                k += 1
    except KeyboardInterrupt:
        result.reason = "interrupted"
        log("interrupted: motors stopped")
    except Terminated:
        result.reason = "terminated"
        log("terminated: motors stopped")
    finally:
        if rec is not None:
            rec.close()
    return result


def _pose_list(pose) -> Optional[List[float]]:
    return None if pose is None else [float(q) for q in pose]


def _sweep(platform: Platform, sector) -> Scan:
    return platform.scan() if sector is None else platform.scan(sector)


def sweeps_duration(ref: Scan, cur: Scan, wall: float) -> float:
    """How long (s) the two sweeps took on the platform's clock.

    From their readings' times where known (in the simulator that is the
    simulated servo and ping timing, not the instant it took to compute
    them), else the measured ``wall`` time.
    """
    if ref.times is None or cur.times is None or len(ref) == 0 or len(cur) == 0:
        return wall
    return float(np.ptp(ref.times) + np.ptp(cur.times))


def sweep_period(ref: Scan, cur: Scan) -> float:
    """Time (s) from one sweep of a pair to the next (fly-back included)."""
    return max(0.0, cur.timestamp - ref.timestamp)
