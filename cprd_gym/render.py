"""Top and side views of the rig (matplotlib, imported lazily by the env)."""

from __future__ import annotations

import numpy as np

from .params import CPRDParams


class Renderer:
    def __init__(self, params: CPRDParams, human: bool = False, size: tuple[float, float] = (8.0, 3.6)) -> None:
        import matplotlib

        if not human:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        self.plt = plt
        self.params = params
        self.human = human
        self.fig, self.axes = plt.subplots(1, 2, figsize=size, dpi=80)
        if human:
            plt.ion()
            plt.show(block=False)

    def draw(self, p, p_ref, anchors, trajectory, trail, t: float) -> np.ndarray:
        prm = self.params
        path, _, _ = trajectory(np.linspace(0.0, trajectory.duration, 200))
        views = ((0, 1, "top view", "x [m]", "y [m]"), (0, 2, "side view", "x [m]", "z [m]"))
        for ax, (i, j, title, xl, yl) in zip(self.axes, views, strict=True):
            ax.clear()
            lo, hi = prm.box_low, prm.box_high
            ax.plot([lo[i], hi[i], hi[i], lo[i], lo[i]], [lo[j], lo[j], hi[j], hi[j], lo[j]], "k-", lw=0.8)
            ax.plot(path[:, i], path[:, j], ":", color="tab:gray", lw=1, label="reference path")
            if len(trail) > 1:
                ax.plot(trail[:, i], trail[:, j], "-", color="tab:blue", lw=1, label="carrier path")
            for a in anchors:
                ax.plot([a[i], p[i]], [a[j], p[j]], "-", color="tab:brown", lw=0.8)
            ax.plot(anchors[:, i], anchors[:, j], "ks", ms=4)
            ax.plot(p_ref[i], p_ref[j], "o", mfc="none", color="tab:green", ms=8, label="reference")
            ax.plot(p[i], p[j], "o", color="tab:red", ms=5, label="carrier")
            ax.set(title=title, xlabel=xl, ylabel=yl, aspect="equal")
        err = 1e3 * float(np.linalg.norm(np.asarray(p) - np.asarray(p_ref)))
        self.axes[0].legend(fontsize=6, loc="upper right")
        self.fig.suptitle(f"t = {t:5.2f} s   tracking error = {err:7.2f} mm", fontsize=9)
        self.fig.tight_layout()
        self.fig.canvas.draw()
        frame = np.asarray(self.fig.canvas.buffer_rgba())[:, :, :3].copy()
        if self.human:
            self.plt.pause(0.001)
        return frame.astype(np.uint8)

    def close(self) -> None:
        self.plt.close(self.fig)
