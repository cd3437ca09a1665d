"""Several hypotheses about which fix is the person's (issue #13 item 4).

The nearest-candidate association (:func:`hll.tracking.track_scans`)
commits to one fix per scan; when the person is not in a scan and a wall
end or a chair leg is near the prediction, the track takes it and may
stay there.  :class:`Hypotheses` keeps up to ``follow.hypotheses`` tracks
instead.  At each scan every track branches into "no fix is the person"
and one branch per candidate fix (:func:`hll.tracking.fix_candidates`),
each with a track score, the log-likelihood ratio of a multiple-hypothesis
tracker: a fix adds ``log(p_detect / clutter[source])`` plus the log
density of its innovation (:meth:`hll.tracking.PersonTracker.log_likelihood`),
a miss adds ``log(1 - p_detect)``; ``p_detect`` is high only where the
sonar should see the person.  Branches whose tracks meet are merged, and
the best ``follow.hypotheses`` kept.

The track the robot follows goes on with the nearest candidate, as the
single association would, unless a branch that took a fix in this scan
scores ``follow.switch_margin`` better: the alternatives recover the person
when later scans agree with them, and do not take over on a tie.
"""

from __future__ import annotations

import copy
import math
from typing import List, NamedTuple, Sequence

import numpy as np

from hll.config import Config
from hll.tracking import (
    Fix,
    PersonTracker,
    fix_candidates,
    fix_sigma,
    fuse,
    learn_static,
    nearest,
    scan_fix,
    to_robot,
)

__all__ = ["Hypotheses", "SOURCES"]

SOURCES = ("legs", "cluster", "standing")
"""Fix sources, in the order of ``follow.clutter``."""


class _Branch(NamedTuple):
    score: float
    track: PersonTracker
    fixes: List[Fix]  # this cycle's
    took: bool  # a fix in this scan


class Hypotheses:
    """A ``fix_source`` of :func:`hll.loop.run_loop` that keeps association hypotheses.

    One instance per run: it remembers the alternatives between cycles.
    Called like :func:`hll.tracking.track_scans`; afterwards ``tracker``
    holds the best track's state, and the fixes returned are that track's
    for this cycle.  The alternatives share ``tracker.static_map``, which
    learns around the followed track only.
    """

    def __init__(self) -> None:
        self.branches: List[_Branch] = []

    def __call__(self, tracker: PersonTracker, pose, exs: Sequence, config: Config) -> List[Fix]:
        """Fuse one cycle's scans (in time order); the followed track's fixes."""
        if tracker.position is None:
            self.branches = []
        elif self.branches:  # the followed track as the loop left it (a miss fused)
            self.branches[0] = _Branch(self.branches[0].score, tracker, [], False)
        else:
            self.branches = [_Branch(0.0, tracker, [], False)]
        self.branches = [b._replace(fixes=[]) for b in self.branches]
        for ex in exs:
            if self.branches:
                self.branches = self._branch(pose, ex, config)
            else:  # no track: EFBLR's target starts one
                fix = scan_fix(tracker, pose, ex, config)
                if fix is not None:
                    first = copy.copy(tracker)
                    fixed = fuse(first, pose, ex, fix, config)
                    self.branches = [_Branch(0.0, first, [fixed], True)]
        if not self.branches:  # still no track
            learn_static(tracker, pose, exs, config)
            return []
        t_end = exs[-1].scan.timestamp
        for b in self.branches[1:]:
            if not b.fixes:  # the loop fuses the followed track's miss itself
                b.track.miss(t_end)
        best = self.branches[0]
        if best.track is not tracker:
            tracker.__dict__.update(best.track.__dict__)
            self.branches[0] = best._replace(track=tracker)
        learn_static(tracker, pose, exs, config)
        return list(best.fixes)

    def _branch(self, pose, ex, config: Config) -> List[_Branch]:
        """Every branch of every hypothesis at scan ``ex``; the followed one first."""
        f = config.follow
        scan = ex.scan
        t_scan = scan.time_of(np.flatnonzero(scan.valid))  # the timestamp if none valid
        clutter = dict(zip(SOURCES, f.clutter))
        children: List[_Branch] = []
        default = None
        for n, b in enumerate(self.branches):
            pd = f.p_detect[0] if _in_view(b.track, pose, t_scan, scan, config) else f.p_detect[1]
            miss = copy.copy(b.track)
            children.append(_Branch(b.score + math.log(1.0 - pd), miss, b.fixes, False))
            if n == 0:
                default = children[-1]
            cands = fix_candidates(b.track, pose, ex, config)
            choice = nearest(ex, cands)
            for cand in cands:
                _, _, idx, source = cand
                child = copy.copy(b.track)
                sigma = fix_sigma(scan, idx, config)
                t, p, _ = fixed = fuse(child, pose, ex, cand[1:], config, sigma)
                score = b.score + math.log(pd / clutter[source])
                score += b.track.log_likelihood(t, p, sigma)
                children.append(_Branch(score, child, b.fixes + [fixed], True))
                if n == 0 and cand is choice:
                    default = children[-1]
        assert default is not None
        first = default
        took = [c for c in children if c.took]
        if took:
            best = max(took, key=lambda c: c.score)
            if best.score > first.score + f.switch_margin:
                first = best
        rest = sorted((c for c in children if c is not first), key=lambda c: -c.score)
        kept: List[_Branch] = []
        for c in [first, *rest]:
            at = c.track.at(t_scan)
            if any(np.linalg.norm(at - k.track.at(t_scan)) <= f.hypothesis_merge for k in kept):
                continue
            kept.append(c)
            if len(kept) == f.hypotheses:
                break
        top = max(k.score for k in kept)
        return [k._replace(score=k.score - top) for k in kept]


def _in_view(track: PersonTracker, pose, t: float, scan, config: Config) -> bool:
    """Whether the sonar should see ``track``'s person in ``scan``: near enough, swept."""
    p = to_robot(pose, track.at(t))
    if float(np.hypot(*p)) > config.follow.far_range:
        return False
    bearing = float(np.arctan2(p[1], p[0]))
    cone = config.legs.beam_half_angle
    return bool(scan.bearings.min() - cone <= bearing <= scan.bearings.max() + cone)
