"""Pictures: the only package that imports matplotlib."""

from safezone.viz.plot import animate_episode, plot_episode

__all__ = ["animate_episode", "plot_episode"]
