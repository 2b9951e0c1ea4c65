"""Real pedestrian trajectories (ETH/BIWI and UCY), shipped as package data.

See ``data/pedestrians/CITATION.md`` for the sources and how to cite them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np
from numpy.typing import NDArray

from safezone.errors import ScenarioError, UnknownNameError

FloatArray = NDArray[np.float64]

#: Seconds per annotated step in every file.
SAMPLE_PERIOD = 0.4
#: Video frames per annotated step.
_FRAMES_PER_STEP = {"eth": 6, "hotel": 10, "univ": 10}


@dataclass(frozen=True)
class PedestrianScene:
    """One recorded scene.

    Attributes
    ----------
    name
        Scene name (the file's stem).
    tracks
        Per person: ``(times, positions)``, ``(n,)`` s from the first frame of the file and
        ``(n, 2)`` m in the scene's own world frame.
    """

    name: str
    tracks: tuple[tuple[FloatArray, FloatArray], ...]

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, s."""
        return float(max(t[-1] for t, _ in self.tracks))

    def speed_percentile(self, q: float) -> float:
        """The ``q``-th percentile (0–100) of the people's speeds between samples, m/s."""
        speeds = [
            np.linalg.norm(np.diff(xy, axis=0), axis=1) / np.diff(t)
            for t, xy in self.tracks
            if len(t) > 1
        ]
        return float(np.percentile(np.concatenate(speeds), q)) if speeds else 0.0

    def present(self, t0: float, t1: float) -> list[int]:
        """Indices of the people with a sample in ``[t0, t1]`` (s) or crossing it."""
        return [i for i, (t, _) in enumerate(self.tracks) if t[0] <= t1 and t[-1] >= t0]


def scene_names() -> list[str]:
    """Names of the shipped scenes."""
    return sorted(_FRAMES_PER_STEP)


@cache
def load_scene(name: str) -> PedestrianScene:
    """Read a shipped scene.

    Raises
    ------
    UnknownNameError
        If there is no such scene.
    ScenarioError
        If the file is malformed.
    """
    if name not in _FRAMES_PER_STEP:
        raise UnknownNameError("pedestrian scene", name, scene_names())
    path = resources.files("safezone") / "data" / "pedestrians" / f"{name}.txt"
    try:
        data = np.loadtxt(str(path), comments="#", dtype=float, ndmin=2)
    except ValueError as exc:
        raise ScenarioError(f"cannot read: {exc}", source=str(path)) from None
    if data.shape[1] != 4:
        raise ScenarioError(
            f"expected 4 columns (frame, id, x, y), got {data.shape[1]}", source=str(path)
        )
    frame0 = data[:, 0].min()
    times = (data[:, 0] - frame0) / _FRAMES_PER_STEP[name] * SAMPLE_PERIOD
    tracks = []
    for pid in np.unique(data[:, 1]):
        rows = data[:, 1] == pid
        order = np.argsort(times[rows], kind="stable")
        t = times[rows][order]
        xy = data[rows][order][:, 2:4]
        keep = np.concatenate([[True], np.diff(t) > 1e-9])  # drop duplicated frames
        tracks.append((t[keep], xy[keep]))
    return PedestrianScene(name=name, tracks=tuple(tracks))
