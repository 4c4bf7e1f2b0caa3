"""Charts: the off-screen matplotlib set-up and the common end of every chart."""
from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib.pyplot on the off-screen Agg backend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_chart(fig, ax, path, legend_size: int = 8, legend: bool = True, outside: bool = False) -> Path:
    """Grid, legend, tight layout, write and close: the end of every chart.

    ``ax`` may be one axes or a sequence of them (each gets grid and legend).
    ``outside``: the legend right of the axes (charts with many curves,
    where a legend inside would hide data).
    """
    axes = ax if isinstance(ax, (list, tuple)) else getattr(ax, "flat", [ax])
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
        if legend and a.get_legend_handles_labels()[0]:
            if outside:
                a.legend(fontsize=legend_size, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
            else:
                a.legend(fontsize=legend_size)
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight" if outside else None)
    pyplot().close(fig)
    return Path(path)
