"""The screening figure: peak load ratio against depth and width, with the geometric repair
rule (depth ≥ 40 mm and width ≥ 200 mm) drawn for comparison. matplotlib, Agg backend."""

from __future__ import annotations

import numpy as np

__all__ = ["screening_figure"]


def screening_figure(depth, width, ratio, lift_off, title=""):
    """A two-panel figure: (a) depth × width, colour = worst load ratio (max load / static
    load over the fleet), lift-off cases ringed; (b) load ratio against depth, colour = width.
    depth, width [m]; ratio [-]; rows with NaN (failed) are left out."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from dafgen.screening.survey import GEOMETRIC_RULE

    depth, width, ratio = (np.asarray(x, float) for x in (depth, width, ratio))
    lift_off = np.asarray(lift_off, bool)
    ok = np.isfinite(depth) & np.isfinite(width) & np.isfinite(ratio)
    d, w, r, lo = depth[ok] * 1e3, width[ok] * 1e3, ratio[ok], lift_off[ok]
    d0, w0 = GEOMETRIC_RULE[0] * 1e3, GEOMETRIC_RULE[1] * 1e3
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    order = np.argsort(r)
    sc = ax1.scatter(w[order], d[order], c=r[order], s=9, cmap="viridis", linewidths=0)
    if lo.any():
        ax1.scatter(w[lo], d[lo], s=26, facecolors="none", edgecolors="red", linewidths=0.6,
                    label="lift-off in some case")
    ax1.axvline(w0, color="k", ls="--", lw=1)
    ax1.axhline(d0, color="k", ls="--", lw=1)
    ax1.text(w0, d0, "  geometric rule:\n  repair if ≥ 40 mm deep\n  and ≥ 200 mm wide",
             va="bottom", ha="left", fontsize=8)
    ax1.set_xscale("log")
    ax1.set_xlabel("width along the travel direction [mm]")
    ax1.set_ylabel("depth [mm]")
    ax1.set_title("worst peak load ratio over the fleet")
    fig.colorbar(sc, ax=ax1, label="max load / static load")
    if lo.any():
        ax1.legend(loc="upper right", fontsize=8)
    sc2 = ax2.scatter(d, r, c=np.log10(w), s=9, cmap="plasma", linewidths=0)
    ax2.axvline(d0, color="k", ls="--", lw=1, label="40 mm depth rule")
    ax2.set_xlabel("depth [mm]")
    ax2.set_ylabel("worst peak load ratio")
    ax2.set_title("load ratio against depth")
    ax2.legend(loc="upper left", fontsize=8)
    cb = fig.colorbar(sc2, ax=ax2, label="log10 width [mm]")
    cb.ax.tick_params(labelsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
