"""Kind ``movie``: a run's /snapshots as a GIF (pillow) or MP4 (ffmpeg on PATH, or the
binary of the imageio-ffmpeg package), each frame drawn as the ``shape`` kind draws
(render.py) with the time and the frame's N_c in the title and one camera for all frames
(each frame is drawn from its own snapshot's topology: a growing run's frames differ in
cell count; the limits cover every frame).  Options:
``fps`` (default 5), ``color`` (sides only: cell heights are stored for /final only),
``cut``, ``elev``, ``azim``, ``title``, ``run``.  Written to a temporary name and renamed."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .data import PlotError
from .mesh3d import drawn_faces, limits_of, principal_frame, view_angles
from .options import Options
from .render import (VIEW_KEYS, draw_faces_3d, edge_width, run_title, run_with_snapshots, setup_3d, side_colors,
                     sides_legend, view_options)
from .style import check_output, new_figure

MOVIE_FORMATS = (".gif", ".mp4")
MOVIE_KEYS = ("run", "fps", "color", *VIEW_KEYS)


def find_ffmpeg() -> str | None:
    """An ffmpeg executable: the one on PATH, else the binary of the imageio-ffmpeg
    package (the ``movies`` extra), else None."""
    import shutil

    found = shutil.which("ffmpeg")
    if found:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return None


def _check_movie_output(out: Path) -> tuple[Path, str | None]:
    """(the checked output path, the ffmpeg to use: None for a GIF)."""
    out = check_output(out, MOVIE_FORMATS, "a movie")
    suffix = out.suffix.lower()
    ffmpeg = None
    if suffix == ".mp4":
        ffmpeg = find_ffmpeg()
        if ffmpeg is None:
            raise PlotError("MP4 needs ffmpeg (on PATH, or pip install 'organoid[movies]'); write .gif")
    return out, ffmpeg


def plot_movie(path: Path, out: Path, options: dict) -> Path:
    """The run's snapshots as a GIF or MP4 movie (Supp. Movies 1-3).

    Written to a
    temporary name and renamed."""
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib import animation

    from ..store import temp_path_for

    given = Options("movie", options, MOVIE_KEYS)
    opts = {"run": given.text("run"), "fps": given.float("fps", 5.0, minimum=0.1),
            "color": given.text("color", "sides"), **view_options(given)}
    if opts["color"].lower() != "sides":
        raise PlotError(f"movie: color={opts['color']} is not available (cell heights are stored for /final only); "
                        "use color=sides")
    out, ffmpeg = _check_movie_output(out)
    run = run_with_snapshots(path, opts["run"], "movie")
    snaps = run["snapshots"]
    cut = opts["cut"]
    if cut == "auto":  # one frame for the whole movie: the final snapshot's
        frame = principal_frame(snaps[-1])
        snaps = [{**sn, "apical": np.asarray(sn["apical"]) @ frame, "basal": np.asarray(sn["basal"]) @ frame}
                 for sn in snaps]
        cut = "y"
    elev, azim = view_angles(cut, opts["elev"], opts["azim"])
    limits = limits_of([np.asarray(s["basal"]) for s in snaps])
    fig, ax = new_figure(5.0, 5.0, subplot_kw={"projection": "3d"})
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.06, top=0.9)
    tmp = temp_path_for(out, out.suffix)  # keep the format's suffix last
    try:
        if ffmpeg:
            writer = animation.FFMpegWriter(fps=opts["fps"], codec="libx264",
                                            extra_args=["-pix_fmt", "yuv420p"])
        else:
            writer = animation.PillowWriter(fps=opts["fps"])
        sides_legend(fig, [np.diff(s["cell_ptr"]) for s in snaps])
        setup_3d(ax, *limits, elev, azim)
        lw = edge_width(len(snaps[0]["cell_ptr"]) - 1, 5.0)
        coll = None
        rc = {"animation.ffmpeg_path": ffmpeg} if ffmpeg else {}
        with matplotlib.rc_context(rc), writer.saving(fig, str(tmp), dpi=100):
            for snap in snaps:
                if coll is not None:
                    coll.remove()
                faces = drawn_faces(snap, cut)
                coll = draw_faces_3d(ax, faces, side_colors(np.diff(snap["cell_ptr"])), elev, azim, lw)
                if isinstance(opts["title"], str):
                    ax.set_title(f"{opts['title']}\n$t$ = {snap['t']:g}", fontsize=9)
                elif opts["title"]:
                    ax.set_title(run_title(run, t=snap["t"], n_cells=len(snap["cell_ptr"]) - 1), fontsize=9)
                writer.grab_frame()
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return out


KINDS = {"movie": plot_movie}
