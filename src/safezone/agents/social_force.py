"""The social force model through ``pysocialforce`` (its import contained).

``pysocialforce`` sets the root logger to DEBUG and opens ``file.log`` in the working
directory when it is imported. :func:`load` imports it once inside a temporary directory,
removes the handlers it added and restores the root logger's level, so that importing
safezone's social-force baseline changes nothing around it.
"""

from __future__ import annotations

import logging
import os
import tempfile
from functools import cache
from types import ModuleType


@cache
def load() -> ModuleType:
    """The ``pysocialforce`` module, imported without side effects on logging or files."""
    root = logging.getLogger()
    level, handlers = root.level, list(root.handlers)
    cwd = os.getcwd()
    disabled = logging.root.manager.disable
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        logging.disable(logging.CRITICAL)  # it logs matplotlib's debug output while importing
        try:
            import pysocialforce
            import pysocialforce.fieldofview
            import pysocialforce.potentials
            import pysocialforce.scene
            import pysocialforce.utils.stateutils
        finally:
            logging.disable(disabled)
            os.chdir(cwd)
            for h in list(root.handlers):
                if h not in handlers:
                    root.removeHandler(h)
                    h.close()
            root.setLevel(level)
    _warm_up(pysocialforce)
    return pysocialforce


def _warm_up(psf: ModuleType) -> None:
    """Compile pysocialforce's numba functions now, not inside the first planning step
    (whose time would otherwise include seconds of JIT compilation), and cache what they
    compile on disk: pysocialforce's ``@njit`` has no ``cache=True``, so without this every
    new process spent ~10 s compiling them again."""
    import sys

    import numpy as np
    from numba.core.dispatcher import Dispatcher

    for name, module in list(sys.modules.items()):
        if name.split(".")[0] != "pysocialforce" or module is None:
            continue
        for f in vars(module).values():
            if isinstance(f, Dispatcher):
                try:
                    f.enable_caching()
                except Exception:  # no writable cache location: compile as before
                    pass

    state = np.array([[0.0, 0.0, 0.1, 0.0, 1.0, 0.0], [1.0, 1.0, 0.0, 0.1, 0.0, 0.0]])
    su = psf.utils.stateutils
    su.desired_directions(state)
    su.speeds(state)
    su.vector_angles(state[:, :2])
    su.left_normal(state[:, :2])
    su.each_diff(state[:, :2])
    su.vec_diff(state[:, :2])
    su.normalize(state[:, :2])
