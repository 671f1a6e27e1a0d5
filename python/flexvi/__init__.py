"""flexvi: calibration of cameras, stereo rigs and hand-eye setups, with honest uncertainties.

The C++ library's pipeline with numpy arrays in and out (docs/python.md):

    import flexvi
    cal = flexvi.calibrate_camera("shots/cam1_*.png", "chessboard:9x7:20")
    cal.camera_matrix, cal.dist_coeffs, cal.rms, cal.std_dev
    he = flexvi.calibrate_handeye(T_base_flange, T_camera_target)   # (N, 4, 4) arrays
    he.T_flange_camera, he.std_dev

Keyword arguments are named as the command line's options ('--no-cache' is no_cache).
Long calls release the GIL and stop on Ctrl-C; `progress` is a callable(stage, done,
total). Errors raise flexvi.Error, a ValueError, with the command line's text; a wrong
type or keyword raises a one-line TypeError naming the argument. The warnings of a result
are also issued through warnings.warn, with the category flexvi.Warning.
"""
import os as _os
import sys as _sys

try:
    import numpy as _numpy  # noqa: F401  (arrays in and out)
except ImportError:  # an interpreter without numpy of its own (pyenv): Debian's python3-numpy
    _debian = "/usr/lib/python3/dist-packages"
    if _os.path.isdir(_os.path.join(_debian, "numpy")) and _debian not in _sys.path:
        _sys.path.append(_debian)
    import numpy as _numpy  # noqa: F401

from . import _flexvi
from ._arguments import wrap_module as _wrap_module
from ._flexvi import *  # noqa: F401,F403
from ._flexvi import Error, __doc__ as _native_doc  # noqa: F401


class Warning(UserWarning):  # noqa: A001  (flexvi.Warning, as flexvi.Error)
    """A warning of a result (its `warnings`), issued through warnings.warn: the
    calibration ran but something about it needs a look (coverage, setup, convergence)."""


# Every function checks its arguments against its signature first (flexvi/_arguments.py).
_wrap_module(globals(), _flexvi, Error, Warning)

# `from flexvi import *` does not shadow the builtin Warning.
__all__ = [k for k in dir(_flexvi) if not k.startswith("_")]

__version__ = "0.1.0"
