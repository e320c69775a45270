"""The thesis's and the rig's numbers drawn on a figure (the experiments' declared
:class:`~hydroservo.experiments.layout.ThesisMark`), each labelled with its source."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["draw_marks", "MARK_STYLES"]

#: How each source is drawn: the thesis black and dashed, the rig red and dotted.
MARK_STYLES = {"thesis": {"color": "k", "ls": "--", "marker": "D"},
               "rig": {"color": "tab:red", "ls": ":", "marker": "*"}}


def draw_marks(figures: Sequence, marks: Sequence) -> None:
    """Draw ``marks`` (ThesisMark-like: figure, axis, kind, value, label, source) on
    ``figures``, in place; a mark on a figure or axis that is not there is skipped (a
    result drawn with fewer traces).

    Parameters
    ----------
    figures : sequence of matplotlib.figure.Figure
    marks : sequence of ThesisMark
    """
    touched = set()
    for mark in marks:
        if mark.figure >= len(figures) or mark.axis >= len(figures[mark.figure].axes):
            continue
        ax = figures[mark.figure].axes[mark.axis]
        style = MARK_STYLES[mark.source]
        if mark.kind == "hline":
            ax.axhline(float(mark.value), color=style["color"], ls=style["ls"], lw=1.3,
                       label=mark.label)
        elif mark.kind == "vline":
            ax.axvline(float(mark.value), color=style["color"], ls=style["ls"], lw=1.3,
                       label=mark.label)
        else:
            xs, ys = [], []
            for v in mark.value:
                if isinstance(v, complex):
                    xs += [v.real, v.real] if v.imag else [v.real]
                    ys += [v.imag, -v.imag] if v.imag else [0.0]
                else:
                    xs.append(float(v[0]))
                    ys.append(float(v[1]))
            ax.scatter(xs, ys, marker=style["marker"], s=70, facecolor="none",
                       edgecolor=style["color"], linewidths=1.6, zorder=5, label=mark.label)
        touched.add((mark.figure, mark.axis))
    for f, a in touched:
        figures[f].axes[a].legend(loc="best", fontsize="small", framealpha=0.85)
