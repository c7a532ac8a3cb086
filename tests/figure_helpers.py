"""What tests read back from a drawn figure."""

from __future__ import annotations


def figure_legends(ax) -> list:
    """The key (the axes' legend), then the legends added below it."""
    from matplotlib.legend import Legend

    return [ax.get_legend(), *(a for a in ax.artists if isinstance(a, Legend))]
