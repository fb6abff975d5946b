"""3-D view of the rig (matplotlib, imported lazily by the env and by ``agents.enjoy``).

:class:`RigView` draws one rig on a matplotlib 3-D axes: the workspace box, the four anchors
K, H, M, N, the carrier hanging from its two parallel ropes (each of the four segments k, h, m, n
drawn as a pair of parallel lines, coloured by the segment's tension; a slack segment, T <= 0, is
dashed grey), the reference path (dotted), the carrier's path so far (blue), the reference point
(green ring) and the carrier (red dot). Its artists are made once and only their data change per
frame, which keeps a frame cheap.

:class:`Renderer` is the env's ``render()``: one :class:`RigView`, a tension colour bar and the time
and tracking error in the title, returned as an RGB array of ``FRAME_SIZE`` (width x height =
640 x 480 pixels, i.e. an array of shape (480, 640, 3), uint8). ``render_mode="human"`` shows the same
figure in a window when a display and an interactive matplotlib backend exist, and otherwise says so
in one line and draws nothing.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from cprd_gym.physics.params import CPRDParams

FRAME_SIZE = (640, 480)  # width, height [pixels] of render_mode="rgb_array"
DPI = 100
ROPE_GAP = 0.03  # drawn distance between the two parallel ropes [m]
SEGMENT_NAMES = ("k", "h", "m", "n")  # anchor K, H, M, N to the carrier
_SAID_NO_WINDOW = False  # "no display" is said once per process, not at every episode


def tension_scale(params: CPRDParams) -> float:
    """Upper end of the tension colour scale [N]: three times the carrier's weight."""
    return 3.0 * params.carrier_mass * params.g


def display_available() -> bool:
    """Whether a window can be opened (an X11 / Wayland display on Linux; assumed elsewhere)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


class RigView:
    """One rig on a 3-D axes; :meth:`update` moves carrier, ropes, paths and colours.

    :param ax: a matplotlib ``Axes3D``.
    :param params: the rig's nominal parameters (box).
    :param anchors: the anchors K, H, M, N, shape (4, 3) [m].
    :param path: the reference path to draw, shape (n, 3) [m].
    :param title: axes title.
    :param tension_max: tension at the top of the colour scale [N].
    """

    def __init__(self, ax, params: CPRDParams, anchors: np.ndarray, path: np.ndarray, title: str, tension_max: float):
        import matplotlib
        from matplotlib.colors import Normalize

        self.ax = ax
        self.anchors = np.asarray(anchors, dtype=np.float64)
        self.cmap = matplotlib.colormaps["plasma"]
        self.norm = Normalize(0.0, tension_max)
        lo, hi = params.box_low, params.box_high
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        for a in range(8):
            for b in range(a + 1, 8):
                if np.sum(corners[a] != corners[b]) == 1:  # box edge
                    ax.plot(*corners[[a, b]].T, color="0.75", lw=0.6)
        ax.plot(*self.anchors.T, "ks", ms=4)
        for name, a in zip("KHMN", self.anchors, strict=True):
            ax.text(a[0], a[1], a[2] + 0.08, name, fontsize=7)
        ax.plot(*np.asarray(path).T, "-", color="tab:green", lw=3.0, alpha=0.35, label="reference path")
        (self.trail,) = ax.plot([], [], [], "-", color="tab:blue", lw=1.0, label="carrier path")
        self.ropes = [ax.plot([], [], [], "-", lw=1.2)[0] for _ in range(8)]
        (self.ref_point,) = ax.plot([], [], [], "o", mfc="none", mec="tab:green", ms=8, label="reference")
        (self.carrier,) = ax.plot([], [], [], "o", color="tab:red", ms=5, label="carrier")
        ax.plot([], [], [], "--", color="0.55", lw=1.0, label="slack segment")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(hi - lo))
        ax.set_xlabel("x [m]", fontsize=7, labelpad=-8)
        ax.set_ylabel("y [m]", fontsize=7, labelpad=-8)
        ax.set_zlabel("z [m]", fontsize=7, labelpad=-8)
        ax.tick_params(labelsize=6, pad=-3)
        ax.set_proj_type("ortho")
        ax.view_init(elev=32, azim=-40)
        ax.set_title(title, fontsize=9)

    @property
    def moving_artists(self) -> list:
        """The artists :meth:`update` changes (everything else is static background)."""
        return [self.trail, *self.ropes, self.ref_point, self.carrier]

    def update(self, p: np.ndarray, p_ref: np.ndarray, tensions: np.ndarray, trail: np.ndarray) -> None:
        """Move the carrier to ``p`` with segment ``tensions`` (K, H, M, N order) [N]; ``trail`` (n, 3)."""
        p = np.asarray(p, dtype=np.float64)
        for j, a in enumerate(self.anchors):
            direction = p - a
            side = np.cross(direction, (0.0, 0.0, 1.0))
            side *= 0.5 * ROPE_GAP / max(float(np.linalg.norm(side)), 1e-9)
            slack = not tensions[j] > 0.0
            for r, sign in enumerate((-1.0, 1.0)):
                line = self.ropes[2 * j + r]
                ends = np.array([a + sign * side, p + sign * side])
                line.set_data_3d(ends[:, 0], ends[:, 1], ends[:, 2])
                line.set_color("0.55" if slack else self.cmap(self.norm(tensions[j])))
                line.set_linestyle("--" if slack else "-")
        self.carrier.set_data_3d([p[0]], [p[1]], [p[2]])
        self.ref_point.set_data_3d([p_ref[0]], [p_ref[1]], [p_ref[2]])
        trail = np.asarray(trail).reshape(-1, 3)
        self.trail.set_data_3d(trail[:, 0], trail[:, 1], trail[:, 2])

    def colorbar(self, fig, ax_or_axes) -> None:
        from matplotlib.cm import ScalarMappable

        bar = fig.colorbar(ScalarMappable(self.norm, self.cmap), ax=ax_or_axes, shrink=0.6, pad=0.02)
        bar.set_label("segment tension [N]", fontsize=7)
        bar.ax.tick_params(labelsize=6)


class Blitter:
    """Redraw only the moving artists over a cached background (axes, ticks, panes and labels are
    the expensive part of a matplotlib 3-D frame, and the view never changes).

    :param fig: an Agg figure.
    :param artists: the artists that change between frames.
    """

    def __init__(self, fig, artists: list) -> None:
        self.fig = fig
        self.artists = artists
        for artist in artists:
            artist.set_animated(True)
        self.background = None

    def frame(self) -> np.ndarray:
        canvas = self.fig.canvas
        if self.background is None:
            canvas.draw()  # animated artists are left out of this
            self.background = canvas.copy_from_bbox(self.fig.bbox)
        else:
            canvas.restore_region(self.background)
        for artist in self.artists:
            self.fig.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def agg_figure(size_px: tuple[int, int]):
    """A matplotlib figure on its own Agg canvas (no pyplot, no global backend change)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size_px[0] / DPI, size_px[1] / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


class Renderer:
    """The env's 3-D frame (``FRAME_SIZE``); ``human=True`` shows it in a window if there is a display.

    :param params: the rig's nominal parameters.
    :param anchors: anchors K, H, M, N (4, 3) [m].
    :param path: reference path (n, 3) [m].
    :param human: open a window instead of only returning pixels.
    """

    def __init__(self, params: CPRDParams, anchors: np.ndarray, path: np.ndarray, human: bool = False) -> None:
        self.window = False
        self.plt = None
        self.fig = None
        if human:
            self.window = self._open_window()
            if not self.window:
                return
            self.fig = self.plt.figure(figsize=(FRAME_SIZE[0] / DPI, FRAME_SIZE[1] / DPI), dpi=DPI)
        else:
            self.fig = agg_figure(FRAME_SIZE)
        ax = self.fig.add_subplot(projection="3d")
        self.fig.subplots_adjust(left=0.0, right=0.92, bottom=0.02, top=0.92)
        self.view = RigView(ax, params, anchors, path, "", tension_scale(params))
        self.view.colorbar(self.fig, ax)
        ax.legend(fontsize=6, loc="upper left")
        self.title = self.fig.text(0.5, 0.96, "", ha="center", va="center", fontsize=9)
        self.blitter = None if self.window else Blitter(self.fig, [*self.view.moving_artists, self.title])

    def _open_window(self) -> bool:
        global _SAID_NO_WINDOW
        if _SAID_NO_WINDOW:
            return False
        if not display_available():
            _SAID_NO_WINDOW = True
            print(
                "render_mode='human': no display found (DISPLAY / WAYLAND_DISPLAY unset); nothing will be shown, "
                "use render_mode='rgb_array'",
                file=sys.stderr,
            )
            return False
        import matplotlib.pyplot as plt

        if plt.get_backend().lower() in ("agg", "pdf", "ps", "svg", "cairo", "template"):
            _SAID_NO_WINDOW = True
            print(
                f"render_mode='human': matplotlib backend {plt.get_backend()!r} cannot open a window; "
                "nothing will be shown, use render_mode='rgb_array'",
                file=sys.stderr,
            )
            return False
        self.plt = plt
        plt.ion()
        return True

    def draw(self, p, p_ref, tensions, trail, t: float) -> np.ndarray | None:
        """The frame at time ``t`` (None in human mode, where it is shown instead)."""
        if self.fig is None:
            return None  # human mode without a display: said once at construction
        self.view.update(p, p_ref, tensions, trail)
        err = 1e3 * float(np.linalg.norm(np.asarray(p) - np.asarray(p_ref)))
        self.title.set_text(f"t = {t:5.2f} s   tracking error = {err:6.2f} mm")
        if self.window:
            self.fig.canvas.draw_idle()
            self.plt.pause(0.001)
            return None
        return self.blitter.frame()

    def close(self) -> None:
        if self.window:
            self.plt.close(self.fig)


VIDEO_SIZE = (1280, 720)  # width, height [pixels] of agents.enjoy's video frames


class ComparisonFigure:
    """Side-by-side replay frame: a controller and PD on the same episode, for ``agents.enjoy``.

    Top: the two rigs in 3-D (:class:`RigView`). Bottom left: tracking error over time of both (the
    episode so far solid, the rest faint). Bottom right: the three motor voltages of both against
    +-u_max. Frame size ``VIDEO_SIZE``.

    :param params: nominal rig parameters (box, carrier mass, u_max).
    :param anchors: anchors (4, 3) [m] of the episode's plant.
    :param path: reference path (n, 3) [m].
    :param traces: two mappings (controller first, PD second) with ``name`` and arrays ``t`` (n,),
        ``p``, ``p_ref`` (n, 3) [m], ``tensions`` (n, 4) [N], ``u`` (n, 3) [V], ``error_mm`` (n,).
    :param u_max: voltage limit [V].
    """

    def __init__(self, params: CPRDParams, anchors: np.ndarray, path: np.ndarray, traces: list[dict], u_max: float):
        self.traces = traces
        self.fig = fig = agg_figure(VIDEO_SIZE)
        grid = fig.add_gridspec(
            2, 2, height_ratios=(2.0, 1.0), left=0.05, right=0.97, bottom=0.08, top=0.92, hspace=0.05, wspace=0.14
        )
        tmax = tension_scale(params)
        self.views = [
            RigView(fig.add_subplot(grid[0, i], projection="3d"), params, anchors, path, tr["name"], tmax)
            for i, tr in enumerate(traces)
        ]
        self.views[0].ax.legend(fontsize=6, loc="upper left")
        self.views[1].colorbar(fig, self.views[1].ax)
        t_end = max(float(tr["t"][-1]) for tr in traces)
        self.err_ax = fig.add_subplot(grid[1, 0])
        self.u_ax = fig.add_subplot(grid[1, 1])
        styles = ("-", "--")
        self.err_lines, self.u_lines, self.cursors = [], [], []
        for tr, style, colour in zip(traces, styles, ("tab:red", "tab:gray"), strict=True):
            self.err_ax.plot(tr["t"], tr["error_mm"], style, color=colour, lw=0.8, alpha=0.25)
            self.err_lines.append(self.err_ax.plot([], [], style, color=colour, lw=1.2, label=tr["name"])[0])
            for k, c in enumerate(("tab:blue", "tab:orange", "tab:green")):
                self.u_ax.plot(tr["t"], tr["u"][:, k], style, color=c, lw=0.6, alpha=0.2)
                label = f"motor {k + 1}" if style == "-" else None
                self.u_lines.append(self.u_ax.plot([], [], style, color=c, lw=0.9, label=label)[0])
        top = max(float(np.max(tr["error_mm"])) for tr in traces)
        self.err_ax.set(xlim=(0, t_end), ylim=(0, 1.05 * max(top, 1e-3)), xlabel="t [s]", ylabel="tracking error [mm]")
        self.err_ax.legend(fontsize=7, loc="upper right")
        for sign in (-1, 1):
            self.u_ax.axhline(sign * u_max, color="k", lw=0.8, ls=":")
        self.u_ax.set(
            xlim=(0, t_end),
            ylim=(-1.15 * u_max, 1.15 * u_max),
            xlabel="t [s]",
            ylabel=f"voltage [V] (limit +-{u_max:g} V)",
        )
        self.u_ax.set_title(f"solid: {traces[0]['name']}, dashed: {traces[1]['name']}", fontsize=8)
        self.u_ax.legend(fontsize=7, loc="upper right", ncol=3)
        for ax in (self.err_ax, self.u_ax):
            ax.tick_params(labelsize=7)
            self.cursors.append(ax.axvline(0.0, color="k", lw=0.6))
        self.title = fig.text(0.5, 0.975, "", ha="center", va="center", fontsize=10)
        moving = [a for view in self.views for a in view.moving_artists]
        self.blitter = Blitter(fig, [*moving, *self.err_lines, *self.u_lines, *self.cursors, self.title])

    def frame(self, t_now: float) -> np.ndarray:
        """Pixels of the frame at simulated time ``t_now``: each trace's last sample at or before it (a
        trace that ended earlier holds its last sample)."""
        parts = []
        for n, (tr, view) in enumerate(zip(self.traces, self.views, strict=True)):
            j = int(np.clip(np.searchsorted(tr["t"], t_now + 1e-9, side="right") - 1, 0, len(tr["t"]) - 1))
            view.update(tr["p"][j], tr["p_ref"][j], tr["tensions"][j], tr["p"][: j + 1])
            self.err_lines[n].set_data(tr["t"][: j + 1], tr["error_mm"][: j + 1])
            for k in range(3):
                self.u_lines[3 * n + k].set_data(tr["t"][: j + 1], tr["u"][: j + 1, k])
            parts.append(f"{tr['name']}: {tr['error_mm'][j]:6.2f} mm")
        for c in self.cursors:
            c.set_xdata([t_now, t_now])
        self.title.set_text(f"t = {t_now:5.2f} s    tracking error  " + "   |   ".join(parts))
        return self.blitter.frame()
