"""Charts: the off-screen matplotlib set-up and the common end of every chart."""
from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib.pyplot on the off-screen Agg backend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_chart(fig, ax, path, legend_size: int = 8, legend: bool = True) -> Path:
    """Grid, legend, tight layout, write and close: the end of every chart.

    ``ax`` may be one axes or a sequence of them (each gets grid and legend).
    """
    axes = ax if isinstance(ax, (list, tuple)) else getattr(ax, "flat", [ax])
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
        if legend and a.get_legend_handles_labels()[0]:
            a.legend(fontsize=legend_size)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    pyplot().close(fig)
    return Path(path)
