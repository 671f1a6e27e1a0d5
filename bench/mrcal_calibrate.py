#!/usr/bin/python3
"""mrcal-calibrate-cameras, run as is, except for its valid-intrinsics region (a
projection-uncertainty map the benches do not use), which on our corners fails with a
non-positive-definite factorisation after the solve has converged. Arguments as for
mrcal-calibrate-cameras."""
import runpy
import sys

import mrcal.calibration

mrcal.calibration._compute_valid_intrinsics_region = lambda *args, **kwargs: None
sys.argv = ["mrcal-calibrate-cameras"] + sys.argv[1:]
runpy.run_path("/usr/bin/mrcal-calibrate-cameras", run_name="__main__")
