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
    """Read a shipped scene (an entry of the same mechanism as a user's recording:
    :func:`load_recording` with the scene's frame period).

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
    return load_recording(str(path), name=name, _frames_per_sample=_FRAMES_PER_STEP[name])


def load_recording(
    path: str,
    frame_period: float | None = None,
    name: str | None = None,
    _frames_per_sample: float | None = None,
) -> PedestrianScene:
    """Read a pedestrian recording in the ETH/UCY text format: one row per sample, four
    columns ``frame id x y`` (frame number, person id, position in m), whitespace or
    comma separated, ``#`` comments.

    Parameters
    ----------
    path
        The file.
    frame_period
        Seconds per unit of the frame column. None: the most common step between a
        person's consecutive frames is one sample of the format's 0.4 s (ETH/UCY annotate
        at 2.5 Hz: frame steps of 6 at 15 fps, 10 at 25 fps).
    name
        The scene's name (default: the file's stem).

    Raises
    ------
    ScenarioError
        If the file cannot be read, is malformed, or holds fewer than 2 people.
    """
    from pathlib import Path

    from safezone.io import MAX_MAP_BYTES, read_text_limited

    text = read_text_limited(path, MAX_MAP_BYTES, "recording")
    rows = [ln.split("#", 1)[0].replace(",", " ").split() for ln in text.splitlines()]
    rows = [r for r in rows if r]
    if not rows:
        raise ScenarioError("the recording has no samples", source=str(path))
    if any(len(r) != 4 for r in rows):
        k = next(i for i, r in enumerate(rows) if len(r) != 4)
        raise ScenarioError(
            f"expected 4 columns (frame, id, x, y), got {len(rows[k])} in sample {k + 1}",
            source=str(path),
        )
    try:
        data = np.array(rows, dtype=float)
    except ValueError as exc:
        raise ScenarioError(f"not numbers: {exc}", source=str(path)) from None
    if not np.all(np.isfinite(data)):
        raise ScenarioError("the recording holds values that are not finite", source=str(path))
    frame0 = data[:, 0].min()
    if frame_period is None and _frames_per_sample is None:
        steps = []
        for pid in np.unique(data[:, 1]):
            f = np.sort(data[data[:, 1] == pid, 0])
            steps.append(np.diff(f)[np.diff(f) > 0])
        all_steps = np.concatenate(steps) if steps else np.zeros(0)
        if len(all_steps) == 0:
            raise ScenarioError(
                "cannot infer the frame period (no person has two samples); give it",
                source=str(path),
            )
        values, counts = np.unique(np.round(all_steps, 9), return_counts=True)
        _frames_per_sample = float(values[np.argmax(counts)])
    if _frames_per_sample is not None:
        times = (data[:, 0] - frame0) / _frames_per_sample * SAMPLE_PERIOD
    else:
        if not (frame_period is not None and np.isfinite(frame_period) and frame_period > 0):
            raise ScenarioError(
                f"frame_period: must be > 0 s, got {frame_period}", source=str(path)
            )
        times = (data[:, 0] - frame0) * frame_period
    tracks = []
    for pid in np.unique(data[:, 1]):
        sel = data[:, 1] == pid
        order = np.argsort(times[sel], kind="stable")
        t = times[sel][order]
        xy = data[sel][order][:, 2:4]
        keep = np.concatenate([[True], np.diff(t) > 1e-9])  # drop duplicated frames
        tracks.append((t[keep], xy[keep]))
    if len(tracks) < 2:
        raise ScenarioError(
            f"the recording has {len(tracks)} person(s); need 2 or more", source=str(path)
        )
    return PedestrianScene(name=name or Path(path).stem, tracks=tuple(tracks))
