"""Test helpers: the lines a figure draws across its axes (matplotlib's axhline and axvline)."""


def hlines(ax) -> list[float]:
    """y of the horizontal lines drawn across the axes (axhline)."""
    return sorted(
        float(ln.get_ydata()[0])
        for ln in ax.lines
        if list(ln.get_xdata()) == [0, 1] and ln.get_ydata()[0] == ln.get_ydata()[1]
    )


def vlines(ax) -> list[float]:
    """x of the vertical lines drawn across the axes (axvline)."""
    return sorted(
        float(ln.get_xdata()[0])
        for ln in ax.lines
        if list(ln.get_ydata()) == [0, 1] and ln.get_xdata()[0] == ln.get_xdata()[1]
    )
