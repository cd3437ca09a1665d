"""Compare two sets of Table III runs, run for run: ``hll experiment compare``.

Two ``hll experiment table3 --reps N`` runs on the same seeds differ only
by what was changed between them (a ``--set``, a patch), so their runs
pair up: the same scenario, loop and simulator seed.  This report
counts the runs that one variant kept and the other did not, and gives
the exact two-sided sign test of those discordant pairs: the chance of a
split at least as uneven if the two were equally good.  By chance alone
won - lost has a standard deviation of sqrt(won + lost), about ±6 runs
for the 30-60 discordant runs typical of two variants of the follow loop
over 200 runs: the size of most differences measured on it
(docs/tuning.md).

It also gives the medians of the track RMSE and the robot-path MAE over
the paired runs (:data:`MEDIANS`): a variant can place better and keep
fewer.

A run is *kept* as in Table III's robustness table
(:func:`hll.experiments.table3.kept`): it ran its whole time
(reason ``"duration"``) and ended with the track on the person.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple

from hll._median import median
from hll.experiments import command
from hll.experiments.table3 import JSON_NAME, kept

__all__ = [
    "Comparison",
    "Row",
    "compare_runs",
    "kept",
    "load_runs",
    "main",
    "markdown_compare",
    "sign_test",
]

Key = Tuple[str, str, int]
"""A run's identity: (scenario, loop, simulator seed)."""

MEDIANS = {
    "track_rmse_m": "track RMSE",
    "robot_path_mae_x_m": "robot-path MAE x",
    "robot_path_mae_y_m": "robot-path MAE y",
}
"""Run fields whose medians a comparison reports (issue #13's accuracy targets), and their names."""


def load_runs(path: str) -> List[Dict[str, Any]]:
    """The run summaries of a ``table3.json``, or of the one in directory ``path``.

    Raises
    ------
    ValueError
        When the file is missing, is not JSON, or is not a list of run
        summaries (each with ``env``, ``seed`` and ``reason``).
    """
    file = os.path.join(path, JSON_NAME) if os.path.isdir(path) else path
    try:
        with open(file, encoding="utf-8") as fh:
            data = json.load(fh)
    except FileNotFoundError:
        msg = f"{file}: no such file (a table3 output directory or its {JSON_NAME})"
        raise ValueError(msg) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{file}: not a {JSON_NAME}: {exc}") from None
    if not isinstance(data, list) or not data:
        raise ValueError(f"{file}: not a {JSON_NAME}: expected a non-empty list of runs")
    for i, s in enumerate(data):
        if not isinstance(s, dict) or not all(k in s for k in ("env", "seed", "reason")):
            raise ValueError(f"{file}: run {i} is not a run summary (env, seed, reason)")
        if not isinstance(s["seed"], int) or isinstance(s["seed"], bool):
            raise ValueError(f"{file}: run {i}: seed {s['seed']!r} is not an integer")
    return data


def _keyed(runs: Sequence[Dict[str, Any]], name: str) -> Dict[Key, Dict[str, Any]]:
    out: Dict[Key, Dict[str, Any]] = {}
    for s in runs:
        key = (str(s["env"]), str(s.get("loop", "ours")), int(s["seed"]))
        if key in out:
            raise ValueError(f"{name}: run {key} appears twice")
        out[key] = s
    return out


def sign_test(won: int, lost: int) -> float:
    """Exact two-sided sign test: P(a split at least this uneven | no difference).

    ``won`` and ``lost`` are the discordant pairs; 1.0 when there are none.
    """
    n = won + lost
    if won < 0 or lost < 0:
        raise ValueError("won and lost must be >= 0")
    if n == 0:
        return 1.0
    k = min(won, lost)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


class Row(NamedTuple):
    """One scenario and loop of a :class:`Comparison`: counts over its paired runs."""

    env: str
    loop: str
    runs: int
    kept_base: int
    kept_new: int
    won: int
    """Runs the new set kept and the base did not."""
    lost: int
    """Runs the base kept and the new set did not."""
    ended_lost_base: int
    """Runs of the base that ended ``"lost"`` (a search that failed)."""
    ended_lost_new: int


@dataclass(frozen=True)
class Comparison:
    """Two run sets paired run for run.

    Attributes
    ----------
    rows : list of Row
        Per scenario and loop, in the base set's order.
    only_base, only_new : int
        Runs with no partner in the other set (left out of every count).
    medians : dict
        Per field of :data:`MEDIANS`: its median over the paired runs of
        the base and of the new set (NaN where no run has it).
    """

    rows: List[Row]
    only_base: int = 0
    only_new: int = 0
    medians: Dict[str, Tuple[float, float]] = field(default_factory=dict)

    @property
    def total(self) -> Row:
        """The counts summed over every row (``env`` and ``loop`` "all")."""
        sums = [sum(getattr(r, f) for r in self.rows) for f in Row._fields[2:]]
        return Row("all", "all", *sums)

    @property
    def p_value(self) -> float:
        """:func:`sign_test` of all the discordant pairs."""
        t = self.total
        return sign_test(t.won, t.lost)


def compare_runs(
    base: Sequence[Dict[str, Any]], new: Sequence[Dict[str, Any]], *, strict: bool = True
) -> Comparison:
    """Pair ``new``'s runs with ``base``'s by (scenario, loop, seed) and count.

    Parameters
    ----------
    base, new : sequence of dict
        Run summaries (:func:`load_runs`); several files' runs may be
        concatenated (seed sets run with ``--seed 0``, ``--seed 20``, ...).
    strict : bool
        Refuse runs without a partner (the two sets were not run on the
        same scenarios and seeds); else leave them out and count them.

    Raises
    ------
    ValueError
        For a run that appears twice in one set, with ``strict`` for a run
        without a partner, and when no run pairs up at all.
    """
    a, b = _keyed(base, "base"), _keyed(new, "new")
    only_a, only_b = [k for k in a if k not in b], [k for k in b if k not in a]
    if strict and (only_a or only_b):
        some = (only_a or only_b)[0]
        raise ValueError(
            f"the run sets differ: {len(only_a)} base runs and {len(only_b)} new runs have "
            f"no partner (e.g. {some}); run both on the same scenarios, --reps and --seed"
        )
    paired = [(key, sa, b[key]) for key, sa in a.items() if key in b]
    counts: Dict[Tuple[str, str], List[int]] = {}
    for key, sa, sb in paired:
        ka, kb = kept(sa), kept(sb)
        la, lb = sa.get("reason") == "lost", sb.get("reason") == "lost"
        row = counts.setdefault(key[:2], [0] * 7)
        for i, x in enumerate((1, ka, kb, kb and not ka, ka and not kb, la, lb)):
            row[i] += int(x)
    if not counts:
        raise ValueError("no run of one set pairs with a run of the other")
    rows = [Row(env, loop, *c) for (env, loop), c in counts.items()]
    medians = {
        f: (_median([p[1].get(f) for p in paired]), _median([p[2].get(f) for p in paired]))
        for f in MEDIANS
    }
    return Comparison(rows, len(only_a), len(only_b), medians)


def _median(values: Sequence[Any]) -> float:
    """The median of the finite numbers among ``values`` (None and NaN left out), or NaN."""
    return median([float(x) for x in values if isinstance(x, (int, float)) and math.isfinite(x)])


def markdown_compare(c: Comparison) -> str:
    """The comparison as a Markdown table with the sign test under it."""
    several = len({r.loop for r in c.rows}) > 1
    lines = [
        '| scenario | runs | kept: base | kept: new | won | lost | ended "lost": base / new |',
        "|---|---|---|---|---|---|---|",
    ]
    for r in c.rows:
        label = f"{r.env} [{r.loop}]" if several else r.env
        lines.append(
            f"| {label} | {r.runs} | {r.kept_base} | {r.kept_new} | {r.won} | {r.lost} | "
            f"{r.ended_lost_base} / {r.ended_lost_new} |"
        )
    t = c.total
    lines.append(
        f"| **all** | {t.runs} | **{t.kept_base}** | **{t.kept_new}** | {t.won} | {t.lost} | "
        f"{t.ended_lost_base} / {t.ended_lost_new} |"
    )
    lines += [
        "",
        "*Won*: runs the new set kept and the base did not; *lost*: the other way round.  "
        f"Two-sided exact sign test of the {t.won + t.lost} discordant runs: "
        f"p = {c.p_value:.3g}.",
    ]
    known = [(n, *c.medians[f]) for f, n in MEDIANS.items() if f in c.medians]
    if known:
        lines.append(
            "Medians over the paired runs, base / new: "
            + "; ".join(f"{n} {_m(x)} / {_m(y)}" for n, x, y in known)
            + "."
        )
    if c.only_base or c.only_new:
        lines.append(
            f"Left out, without a partner: {c.only_base} base runs, {c.only_new} new runs."
        )
    return "\n".join(lines)


def _m(v: float) -> str:
    return "—" if math.isnan(v) else f"{v:.3f} m"


def _name(paths: Sequence[str]) -> str:
    return ", ".join(os.path.basename(os.path.normpath(p)) for p in paths)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``hll experiment compare``: pair two sets of Table III runs and test the difference."""
    inv = command.Invocation.of("hll experiment compare", argv)
    ap = command.parser(
        "Compare two sets of Table III runs (hll experiment table3 --reps N) run for run: "
        "per scenario, how many each kept, how many runs one kept and the other did not, "
        "and the exact sign test of those.",
        "compare",
    )
    ap.add_argument(
        "--base",
        nargs="+",
        required=True,
        metavar="RUN",
        help="table3 output directories (or their table3.json) of the reference; several "
        "are pooled (seed sets run with --seed 0, --seed 20, ...)",
    )
    ap.add_argument(
        "--new", nargs="+", required=True, metavar="RUN", help="the same for the variant"
    )
    ap.add_argument(
        "--partial",
        action="store_true",
        help="leave out runs without a partner instead of refusing the comparison",
    )
    command.add_report_file(ap)
    a = ap.parse_args(inv.argv)
    try:
        base = [s for p in a.base for s in load_runs(p)]
        new = [s for p in a.new for s in load_runs(p)]
        c = compare_runs(base, new, strict=not a.partial)
    except ValueError as exc:
        return inv.fail(exc)
    text = f"# {inv.line()}\n\nbase: {_name(a.base)}; new: {_name(a.new)}\n\n" + markdown_compare(c)
    command.print_report(text, a.out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
