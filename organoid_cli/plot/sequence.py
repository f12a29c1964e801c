"""Kind ``sequence``: one run's shape along its snapshots (Supp. Fig. 7; also the shape
of a growing run over time).  Top, renders of the snapshots nearest to ``times`` in a
row, each titled with its time, the label the classifier gives that snapshot and its
branches; bottom, the number of branches, buds and invaginations of every snapshot
against t (analysis.runs.snapshot_labels: the classifier of ``organoid classify`` on
each snapshot's shape), with the activity of the trace (k_T1, or sigma of the OU scheme)
on a second axis.  Options: ``run`` (a run-id prefix in a directory), ``times``
(comma-separated, default up to 6 snapshots evenly spread over the main phase),
``cut``, ``elev``, ``azim``, ``title``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .data import PlotError
from .mesh3d import limits_of
from .options import Options
from .render import VIEW_KEYS, draw_shape, run_title, run_with_snapshots, sides_legend, view_options
from .style import OKABE_ITO, RATE_UNIT, check_output, fmt, new_figure, save

SEQUENCE_KEYS = ("run", "times", *VIEW_KEYS)
#: most renders in the row
MAX_FRAMES = 8
#: renders of the default row
DEFAULT_FRAMES = 6


def pick_snapshots(times: list[float], wanted: list[float] | None, n_default: int = DEFAULT_FRAMES) -> list[int]:
    """Indices of the snapshots to render: the nearest to each wanted time (in the order
    given, a snapshot once), or by default ``n_default`` spread evenly over the snapshots
    of the main phase (t >= 0), the first and the last among them."""
    t = np.asarray(times, dtype=float)
    if wanted:
        out: list[int] = []
        for w in wanted:
            i = int(np.argmin(np.abs(t - w)))
            if i not in out:
                out.append(i)
        return out
    main = np.flatnonzero(t >= 0.0)
    main = main if main.size else np.arange(t.size)
    if main.size <= n_default:
        return [int(i) for i in main]
    return [int(main[round(j)]) for j in np.linspace(0, main.size - 1, n_default)]


def _times_option(opts: Options) -> list[float] | None:
    text = opts.text("times")
    if text is None:
        return None
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise PlotError(f"sequence: times={text!r}: expected comma-separated numbers, e.g. times=0,250,500") from None
    if not values:
        raise PlotError("sequence: times= is empty")
    if len(values) > MAX_FRAMES:
        raise PlotError(f"sequence: times= names {len(values)} times; at most {MAX_FRAMES}")
    return values


def plot_sequence(path: Path, out: Path, options: dict) -> Path:
    """One run's snapshots in a row, with the branches, buds and invaginations of every
    snapshot against t (Supp. Fig. 7)."""
    import matplotlib.pyplot as plt

    from ..analysis.runs import snapshot_labels

    given = Options("sequence", options, SEQUENCE_KEYS)
    opts = {"run": given.text("run"), "times": _times_option(given), **view_options(given)}
    check_output(out)
    run = run_with_snapshots(path, opts["run"], "sequence")
    snaps = run["snapshots"]
    chosen = pick_snapshots([s["t"] for s in snaps], opts["times"])
    labels = snapshot_labels(run)
    n = len(chosen)
    fig, first = new_figure(max(2.3 * n, 6.0), 5.6, layout="constrained")
    try:
        first.remove()  # the figure is a grid: n renders over one plot
        grid = fig.add_gridspec(2, n, height_ratios=(1.25, 1.0))
        limits = limits_of([np.asarray(snaps[i]["basal"]) for i in chosen])
        for j, i in enumerate(chosen):
            ax = fig.add_subplot(grid[0, j], projection="3d")
            draw_shape(ax, snaps[i], "sides", opts["cut"], opts["elev"], opts["azim"], limits=limits)
            row = labels[i]
            ax.set_title(f"$t$ = {fmt(row['t'])}\n{row['label']}, {row['n_branches']} branch"
                         + ("es" if row["n_branches"] != 1 else ""), fontsize=8, pad=0)
        ax = fig.add_subplot(grid[1, :])
        t = np.array([row["t"] for row in labels])
        for key, name, color, marker in (("n_branches", "branches", OKABE_ITO["vermillion"], "o"),
                                         ("n_buds", "buds", OKABE_ITO["green"], "s"),
                                         ("n_invaginations", "invaginations", OKABE_ITO["blue"], "^")):
            ax.plot(t, [row[key] for row in labels], marker=marker, markersize=4, linewidth=1.0, color=color,
                    label=name)
        for i in chosen:
            ax.axvline(labels[i]["t"], color="#bbbbbb", linestyle=":", linewidth=0.8, zorder=0)
        ax.set_xlabel(r"time $t$ [$\tau_0$]")
        ax.set_ylabel("features of the snapshot")
        ax.yaxis.get_major_locator().set_params(integer=True)
        _activity_axis(ax, run)
        ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), frameon=False, ncol=3, fontsize=8)
        sides_legend(fig, [np.diff(snaps[i]["cell_ptr"]) for i in chosen], loc="outside lower center", fontsize=8)
        if opts["title"]:
            fig.suptitle(opts["title"] if isinstance(opts["title"], str) else run_title(run), fontsize=9)
    except BaseException:
        plt.close(fig)
        raise
    return save(fig, out)


def _activity_axis(ax, run: dict) -> None:
    """The activity of the trace (k_t1, or sigma of the OU scheme) on a twin axis, if any."""
    trace = run.get("trace") or {}
    scheme = (run.get("spec", {}).get("activity", {}) or {}).get("scheme")
    column, symbol = ("sigma", r"$\sigma(t)$") if scheme == "ou" else ("k_t1", rf"$k_{{\rm T1}}(t)$ {RATE_UNIT}")
    if column not in trace or "t" not in trace or not np.any(np.asarray(trace[column]) > 0):
        return
    twin = ax.twinx()
    ax.set_zorder(twin.get_zorder() + 1)  # the counts over the shaded activity
    ax.patch.set_visible(False)
    twin.fill_between(np.asarray(trace["t"]), np.asarray(trace[column]), color="#999999", alpha=0.2, linewidth=0,
                      step="post")
    twin.set_ylabel(f"activity {symbol}", color="#666666")
    twin.set_ylim(bottom=0.0)
    twin.tick_params(axis="y", colors="#666666")


KINDS = {"sequence": plot_sequence}
