"""EFBLR: edge-feature leg recognition on a sonar range array (paper §III-B).

The range array holds one range per servo direction, S_max where there was
no echo (or a reading beyond S_max).  Vertical edges are range jumps larger
than ``edge_threshold`` between neighbouring directions: *falling* (F) where
the range drops as the bearing grows, *rising* (R) where it grows; runs of
same-kind edges on consecutive readings merge into one.  Leg patterns are
edge strings with geometric limits (paper Fig. 3):

========  ==============  ==================================================
pattern   edges           limits
========  ==============  ==================================================
TLA       F R F R         both legs ``wid``, gap ``sin``, ranges within stp(J) low
SJM       F R F R         both legs ``wid``, range difference ``stp_j``
SJM       F F R / F R R   the near leg ``wid``, range difference ``stp_j`` (*)
FWS       F R F R         both legs ``wid``, range difference ``stp_f`` (**)
FWS       F F R / F R R   the near leg ``wid``, range difference ``stp_f``
TLT       F R             width ``tog`` (legs together, + ``sweep_blur``), or
                          ``wid`` (one leg)
========  ==============  ==================================================

(*) Our addition: under a 30° cone the near leg of a short jump hides the
far leg's inner edge, so a short jump shows as the occluded form of a
straddle, told apart from it by the step length.

(**) Our addition: the paper defines FWS as a triplet only.  A far leg
standing beside the near one rather than behind it shows both its edges, a
quadruplet; ``LegConfig.fws_separate`` (default True) accepts it,
``hll.config.PAPER`` does not.

Patterns are searched in that priority order (two legs apart before a
forward straddle before legs together); the edges of a found pattern are
consumed before the next search.  A leg segment that reaches the first or
last bearing of the sweep is refused: the object may go on beyond the field
of view, so its width, on which every limit rests, is not measured (static
objects cut by the border shift their centroid between sweeps, survive SCE
and were the commonest false target).

Beam-aware measurement: a cone of half-angle h sees an object from h before
its edge to h after, so an object subtending 2α is reported over 2α + 2h and
a gap of 2γ over 2γ − 2h.  With ``beam_aware`` (default) widths and gaps are
measured with that smear removed; the paper's leg limits cannot hold for raw
chords under a 30° cone (a 12 cm leg at 50 cm appears 33 cm wide).

Deviations from the paper, each measured on the simulator (README "Leg
extraction", ``docs/extraction.md``):

* ``sweep_blur``: a walker's legs move while the servo sweeps over them, so
  a legs-together blob is allowed to exceed ``tog`` by this much;
* ``swing_narrow``: the near leg of a two-leg pattern may be narrower than
  ``wid`` by this much (the swinging leg crossing the beam against the
  sweep shows a short arc); a lone segment keeps the paper's limit;
* stance legs (:func:`find_stance_patterns`): the standing leg of a walker,
  removed by SCE as static, is given back as the second leg of a two-leg
  pattern whose other leg moved; a moving near leg of such a pattern may
  be narrower still (``stance_narrow``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import List, Optional, Sequence, Tuple

import numpy as np

from hll._median import median, median3
from hll.config import LegConfig
from hll.scan import Scan

PATTERNS = ("TLA", "SJM", "FWS", "TLT")


@dataclass(frozen=True)
class Edge:
    """A vertical edge between readings ``index - 1`` and ``index`` (merged run: first..last)."""

    kind: str  # "F" or "R"
    first: int
    last: int


@dataclass
class LegPattern:
    """A recognised leg pattern.

    Attributes
    ----------
    kind : str
        One of :data:`PATTERNS`.
    edges : tuple of Edge
    segments : list of (int, int)
        Reading index ranges (inclusive) of each leg (one for TLT).
    indices : ndarray
        Reading indices of all the pattern's leg points.
    centre : (2,) ndarray
        Mean of the leg points (robot frame, m).
    slack : bool
        The pattern holds only with ``swing_narrow``'s slack (its near leg
        is narrower than ``wid``): :func:`select_target` ranks it after
        every pattern within the paper's limits.
    """

    kind: str
    edges: Tuple[Edge, ...]
    segments: List[Tuple[int, int]]
    indices: np.ndarray = field(repr=False)
    centre: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    slack: bool = False


def range_array(scan: Scan, s_max: float, despike: bool = False) -> np.ndarray:
    """A_rg: the scan's ranges with NaN (and anything beyond S_max) set to S_max.

    With ``despike``, a reading that differs from both neighbours in the
    same direction is replaced by the median of the three (one dropout
    inside a leg's arc, or one stray echo, makes no edges).
    """
    r = np.where(np.isnan(scan.ranges), s_max, scan.ranges)
    r = np.minimum(r, s_max)
    if despike and r.size >= 3:
        mid = median3(r[:-2], r[1:-1], r[2:])
        r = np.concatenate(([r[0]], mid, [r[-1]]))
    return r


def vertical_edges(
    rg: np.ndarray, threshold: float, background: Optional[float] = None
) -> List[Edge]:
    """Falling and rising edges of a range array, same-kind runs merged.

    With ``background``, the sweep is taken to start and end on it, so an
    object at the first or last bearing still has both edges.
    """
    if background is not None:
        padded = vertical_edges(np.concatenate(([background], rg, [background])), threshold)
        return [Edge(x.kind, x.first - 1, x.last - 1) for x in padded]
    d = np.diff(rg)
    kinds = np.where(d < -threshold, "F", np.where(d > threshold, "R", ""))
    edges: List[Edge] = []
    for i, k in enumerate(kinds, start=1):
        if not k:
            continue
        if edges and edges[-1].kind == k and edges[-1].last == i - 1:
            edges[-1] = Edge(k, edges[-1].first, i)
        else:
            edges.append(Edge(k, i, i))
    return edges


class _Geometry:
    """Widths, gaps and ranges of reading segments, optionally beam-aware."""

    def __init__(self, scan: Scan, rg: np.ndarray, config: LegConfig) -> None:
        self.b = scan.bearings
        self.rg = rg
        self.step = median(np.diff(self.b)) if len(self.b) > 1 else 0.0
        self.smear = config.beam_half_angle if config.beam_aware else 0.0
        self.leg_radius = 0.25 * (config.wid[0] + config.wid[1])
        self._ranges: dict = {}  # (a, z) -> median: the patterns ask for the same segments

    def range_of(self, a: int, z: int) -> float:
        key = (a, z)
        r = self._ranges.get(key)
        if r is None:
            r = self._ranges[key] = median(self.rg[a : z + 1])
        return r

    def width(self, a: int, z: int, cylinder: bool = True) -> float:
        """Width of the object seen on readings a..z.

        Raw: the chord between the end readings.  Beam-aware: the object
        subtends ``ext`` = the readings' span (one step each) less the cone.
        A cylinder (one leg) whose nearest surface is at range r and which
        subtends 2α has diameter 2 r sin α / (1 - sin α); two legs together
        (``cylinder=False``) are measured by the chord 2 (r + ρ) sin α at the
        legs' centres, ρ being half the middle of the ``wid`` limits.
        """
        r = self.range_of(a, z)
        if not self.smear:
            return 2.0 * r * np.sin((self.b[z] - self.b[a]) / 2)
        ext = (z - a + 1) * self.step - 2 * self.smear
        s = np.sin(min(max(ext, 0.0), np.pi / 2) / 2)
        return 2.0 * r * s / (1.0 - s) if cylinder else 2.0 * (r + self.leg_radius) * s

    def gap(self, z1: int, a2: int) -> float:
        """Free space between the object ending at z1 and the one starting at a2."""
        ext = self.b[a2] - self.b[z1] + (2 * self.smear - self.step if self.smear else 0.0)
        r = min(self.range_of(z1, z1), self.range_of(a2, a2))
        return 2.0 * r * np.sin(max(ext, 0.0) / 2)


def _within(v: float, lim: Sequence[float], open_low: bool = False, slack: float = 0.0) -> bool:
    lo, hi = lim
    return (lo < v if open_low else lo <= v) and v <= hi + slack


def _segment(falling: Edge, rising: Edge) -> Tuple[int, int]:
    """Readings of the object between a falling and the following rising edge."""
    return falling.last, rising.first - 1


def _pair(
    kind: str, near: Tuple[int, int], far: Tuple[int, int], dr: float, geo, c, gap, narrow=0.0
):
    """Two legs: ``near`` must be a leg; the range difference decides the pattern.

    ``narrow`` lowers ``wid``'s lower limit for the near leg (see ``swing_narrow``).
    """
    if not _within(geo.width(*near), (c.wid[0] - narrow, c.wid[1])):
        return None
    if kind == "TLA":
        ok = dr < c.stp_j[0] and (gap is None or _within(gap, c.sin))
    elif kind == "SJM":
        ok = _within(dr, c.stp_j)
    else:
        ok = _within(dr, c.stp_f, open_low=True)
    return [near, far] if ok else None


def _match(
    kind: str, e: Sequence[Edge], geo: _Geometry, c: LegConfig, blur: float = 0.0, narrow=0.0
):
    """Segments if edges ``e`` form pattern ``kind`` under the limits, else None.

    ``blur`` is the slack on ``tog``'s upper limit (see ``sweep_blur``),
    ``narrow`` that on the near leg's lower ``wid`` limit (``swing_narrow``).
    """
    ks = "".join(x.kind for x in e)
    if kind == "TLT":
        if ks != "FR":
            return None
        s = _segment(e[0], e[1])
        one_leg = _within(geo.width(*s), c.wid)
        together = _within(geo.width(*s, cylinder=False), c.tog, slack=blur)
        return [s] if one_leg or together else None
    if ks == "FRFR":  # two separate legs
        s1, s2 = _segment(e[0], e[1]), _segment(e[2], e[3])
        if not _within(geo.width(*s2), c.wid):
            return None
        r1, r2 = geo.range_of(*s1), geo.range_of(*s2)
        near, far = (s1, s2) if r1 <= r2 else (s2, s1)
        return _pair(kind, near, far, abs(r1 - r2), geo, c, geo.gap(s1[1], s2[0]), narrow)
    if ks in ("FFR", "FRR"):  # the near leg hides the far one's inner edge
        if ks == "FFR":
            far, near = (e[0].last, e[1].first - 1), _segment(e[1], e[2])
        else:
            near, far = _segment(e[0], e[1]), (e[1].last, e[2].first - 1)
        if far[1] < far[0]:
            return None
        return _pair(
            kind, near, far, geo.range_of(*far) - geo.range_of(*near), geo, c, None, narrow
        )
    return None


#: The search order (pattern, number of edges): priority TLA > SJM > FWS > TLT,
#: each in its separate form (4 edges) before its occluded form (3 edges).
_FORMS = (
    ("TLA", 4), ("TLA", 3), ("SJM", 4), ("SJM", 3), ("FWS", 4), ("FWS", 3), ("TLT", 2),
)  # fmt: skip


def find_leg_patterns(
    scan: Scan, config: LegConfig = LegConfig(), *, moving: bool = False
) -> List[LegPattern]:
    """All leg patterns of a (refined) scan, in priority order then by bearing.

    Parameters
    ----------
    scan : Scan
        The refined scan (or any scan).
    config : LegConfig
    moving : bool
        The scan holds moving objects only (SCE's refined scan): a
        legs-together blob may then exceed ``tog`` by ``sweep_blur``, the
        legs having moved while the beam passed over them.  A still object
        is held to the paper's limit.  Likewise the near leg of a two-leg
        pattern may be ``swing_narrow`` under ``wid``'s lower limit.
        (FWS's separate form only with ``config.fws_separate``.)
    """
    rg = range_array(scan, config.s_max, config.despike)
    edges = vertical_edges(rg, config.edge_threshold, background=config.s_max)
    geo = _Geometry(scan, rg, config)
    blur = config.sweep_blur if moving else 0.0
    narrow = config.swing_narrow if moving else 0.0
    used = np.zeros(len(edges), dtype=bool)
    found: List[LegPattern] = []
    for kind, n in _FORMS:
        if kind == "FWS" and n == 4 and not config.fws_separate:
            continue  # the paper's FWS is a triplet only
        j = 0
        while j + n <= len(edges):
            if used[j : j + n].any():
                j += 1
                continue
            segs = _match(kind, edges[j : j + n], geo, config, blur, narrow)
            if segs is None:
                j += 1
                continue
            if any(a == 0 or z == len(rg) - 1 for a, z in segs):
                j += 1  # cut by the sweep's border: its width is not measured
                continue
            idx = np.concatenate([np.arange(a, z + 1) for a, z in segs])
            idx = idx[scan.valid[idx]]
            if idx.size == 0:
                j += 1
                continue
            r, b = scan.ranges[idx], scan.bearings[idx]
            centre = np.array([np.mean(r * np.cos(b)), np.mean(r * np.sin(b))])
            slack = narrow > 0 and _match(kind, edges[j : j + n], geo, config, blur) is None
            found.append(LegPattern(kind, tuple(edges[j : j + n]), segs, idx, centre, slack))
            used[j : j + n] = True
            j += n
    return found


def find_stance_patterns(
    scan: Scan, restored: np.ndarray, config: LegConfig = LegConfig(), *, moving: bool = True
) -> List[LegPattern]:
    """Two-leg patterns that pair a moving leg with a restored stance leg.

    ``scan`` is the refined scan with the stance candidates' readings put
    back (``restored`` marks them, see
    :func:`hll.clustering.stance_candidates`).  A pattern is kept only if
    one of its legs is mostly moving readings and the other mostly restored
    ones, and every restored leg is no wider than a leg (``wid``'s upper
    limit): a wall or table behind a moving leg gives no pattern.  When the
    near leg is the moving one, its width may be ``stance_narrow`` (instead
    of ``swing_narrow``) under ``wid``'s lower limit; such a pattern is
    ``slack`` and ranks last (:func:`select_target`).  With ``moving``
    False (a scan of still legs, see ``LegConfig.still_slack``) no slack
    applies: the paper's limits hold.
    """
    restored = np.asarray(restored, dtype=bool)
    if not restored.any():
        return []
    rg = range_array(scan, config.s_max, config.despike)
    geo = _Geometry(scan, rg, config)
    out = []
    wide = replace(config, swing_narrow=max(config.swing_narrow, config.stance_narrow))
    plain = {_key(q) for q in find_leg_patterns(scan, config, moving=moving)}
    for p in find_leg_patterns(scan, wide if moving else config, moving=moving):
        if len(p.segments) < 2:
            continue
        extra = _key(p) not in plain  # holds only with stance_narrow
        kinds = []
        for a, z in p.segments:
            v = scan.valid[a : z + 1]
            back = bool(v.any()) and restored[a : z + 1][v].mean() >= 0.5
            if back and geo.width(a, z) > config.wid[1]:
                break
            kinds.append(back)
        else:
            if extra and kinds[0]:
                continue  # the slack is for a moving near leg, not a restored one
            if any(kinds) and not all(kinds):
                out.append(p)
    return out


def _key(p: LegPattern) -> Tuple:
    """A pattern's identity: its kind and reading segments."""
    return (p.kind,) + tuple((int(a), int(z)) for a, z in p.segments)


def merge_patterns(base: Sequence[LegPattern], extra: Sequence[LegPattern]) -> List[LegPattern]:
    """``extra`` patterns, then the ``base`` ones that share no reading with them."""
    taken = np.concatenate([p.indices for p in extra]) if extra else np.empty(0, np.intp)
    return list(extra) + [p for p in base if not np.isin(p.indices, taken).any()]


def select_target(
    patterns: Sequence[LegPattern], near: Optional[np.ndarray] = None, gate: float = 0.5
) -> Optional[LegPattern]:
    """The target's pattern.

    Without ``near`` (no track yet): the highest-priority pattern, the
    nearest to the robot among equals; a pattern that holds only with
    ``swing_narrow``'s slack ranks after every other (``LegPattern.slack``:
    a static object that survived SCE must not win over the legs through
    the slack).  With ``near`` (where the tracker
    expects the legs, robot frame): the pattern nearest to it within
    ``gate`` metres whatever its kind, since once a person is tracked a
    distant two-legs-apart look-alike must not win over their legs
    together; ``None`` if no pattern is that close.
    """
    if not patterns:
        return None
    if near is None:
        return min(
            patterns,
            key=lambda p: (p.slack, PATTERNS.index(p.kind), float(np.linalg.norm(p.centre))),
        )
    anchor = np.asarray(near, dtype=np.float64)
    best = min(patterns, key=lambda p: float(np.linalg.norm(p.centre - anchor)))
    return best if np.linalg.norm(best.centre - anchor) <= gate else None
