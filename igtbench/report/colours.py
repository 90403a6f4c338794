"""The colours of every picture (figures, the replay page, the live page), without matplotlib, so
a page's scene is made without importing a plotting library: one per link, one per obstacle (by
index, never by name), one for a robot's static base."""

from __future__ import annotations

LINK_COLOURS = ["#4c72b0", "#dd8452", "#55a868", "#8172b3", "#c44e52", "#937860", "#da8bc3",
                # then matplotlib's tab20, for robots with more links
                "#1f77b4", "#aec7e8", "#ff7f0e", "#ffbb78", "#2ca02c", "#98df8a", "#d62728", "#ff9896",
                "#9467bd", "#c5b0d5", "#8c564b", "#c49c94", "#e377c2", "#f7b6d2", "#7f7f7f", "#c7c7c7",
                "#bcbd22", "#dbdb8d", "#17becf", "#9edae5"]
OBSTACLE_GREYS = ["#999999", "#b3a38f", "#8f9fb3", "#a3b38f", "#b38fa8", "#7f7f7f"]
BASE_COLOUR = "#555555"


def link_colour(index: int) -> str:
    return LINK_COLOURS[index % len(LINK_COLOURS)]


def obstacle_colour(index: int) -> str:
    return OBSTACLE_GREYS[index % len(OBSTACLE_GREYS)]


def scene_obstacle_colour(colours: tuple[str | None, ...], index: int) -> str:
    """Obstacle ``index``'s colour: its scene file's, else one by index."""
    given = colours[index] if index < len(colours) else None
    return given or obstacle_colour(index)
