"""The two ways the package compiles code with Numba.

* :data:`helper`: a small function that the loops call.  Inlined into its caller at Numba's
  IR level, so that the robots' state stays in registers (the loops run about twice as fast
  as with calls).
* :data:`loop`: a learner's whole run.  Compiled without Numba's reference counting
  (``_nrt=False``): the atomic counts that Numba keeps for every array handed to an inlined
  helper were about half of a step.  Such a loop cannot allocate, so its callers hand it every
  array it needs (its tables and scratch space), bundled in NamedTuples.

Both use NumPy's error model (a float division by zero gives inf or nan instead of raising,
which a loop without reference counting could not do), and both are cached on disk
(:func:`coordlearn._configure_numba_cache` keys the cache on the package's sources).
``_nrt`` is a private Numba option (numba is pinned); its type stubs do not list it.
Numba freezes module-level constants into its cache, so every parameter reaches a compiled
function as an argument (:class:`coordlearn.env.config.Kernel`).
"""

from __future__ import annotations

from numba import njit

helper = njit(cache=True, inline="always", error_model="numpy")
loop = njit(cache=True, error_model="numpy", _nrt=False)  # type: ignore[call-overload]
