"""The comparison's figure: travel time against minimum clearance, one colour per method."""

from __future__ import annotations

#: Each method's colour and marker.
STYLE = {"governor": ("tab:blue", "o"), "cbf_qp": ("tab:orange", "s"), "constant_speed": ("tab:green", "^")}


def comparison_figure(rows: list[dict], path: str) -> None:
    """Writes the figure of comparison rows to ``path`` (.png, .pdf or .svg).

    Runs that did not arrive are drawn at the right edge with a hollow marker
    (their travel time is undefined); below the dashed line is a collision.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, ax = plt.subplots(figsize=(6.4, 4.2))
    arrived = [r["travel_time"] for r in rows if r["outcome"] == "reached"]
    edge = 1.05 * max(arrived) if arrived else 1.0
    for method, (colour, marker) in STYLE.items():
        mine = [r for r in rows if r["method"] == method]
        if not mine:
            continue
        done = [r for r in mine if r["outcome"] == "reached"]
        other = [r for r in mine if r["outcome"] != "reached"]
        ax.scatter([r["travel_time"] for r in done], [r["min_clearance"] for r in done], s=14, color=colour,
                   marker=marker, label=f"{method} ({len(done)}/{len(mine)} arrived)", alpha=0.8)
        if other:
            ax.scatter([edge] * len(other), [r["min_clearance"] for r in other], s=18, facecolors="none",
                       edgecolors=colour, marker=marker, alpha=0.9)
    ax.axhline(0.0, color="0.3", ls="--", lw=0.8)
    ax.set_xlabel("travel time [s] (hollow at the right: did not arrive)")
    ax.set_ylabel("minimum clearance [m] (< 0: collision)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
