"""The amphibot entry script's package.

The study commands (sweep, reproduce, compare) run one worker process per core; a
multithreaded BLAS inside each (the kriging model's 40 x 40 solves) would only
oversubscribe the cores, so it is held to one thread unless the user chose otherwise.
This must happen before numpy is first imported, hence here.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
