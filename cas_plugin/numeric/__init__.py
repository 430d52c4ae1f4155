"""The numeric cross-check: independent numeric evidence beside the symbolic verdicts.

Nothing here uses Taylor coefficients or Gröbner bases.  A model is simulated as
a robot would see it -- a path of sensor points ``s_i`` on the contact manifold
``F(p_hat, s) = 0`` -- and then fitted by MINPACK's Levenberg-Marquardt
(:func:`scipy.optimize.leastsq`; :func:`scipy.optimize.least_squares` where there are
fewer residuals than unknowns) from many random starts:

* identifiability: fit ``p`` to the model's own path; the zero-residual
  solutions form one cluster (global), several (local) or a continuum
  (unidentifiable: the Jacobian of the stacked residuals ``[F(p, s_i); H(p)]``
  has rank below the number of unknowns);
* distinguishability: fit model B to a path of model A (and the reverse); the
  smallest residual, as a distance in sensor space relative to the path's
  spread, separates "fits exactly" from "cannot fit".

A force-torque model's wrench readings are simulated as its contacts exert them,
``w = sum_i lambda_i W_i`` with ``lambda_i > 0`` along a path of its pose equations.

Sensor data only see zero sets, while the paper's Taylor-coefficient test
compares functions, so every result has two levels: what the data show, and the
*same-function* level, which is what Definitions 3 and 4 decide and what the
cross-check compares with the symbolic verdicts.

Modules, each importing only those listed before it:

* :mod:`~cas_plugin.numeric.records` -- record bases: run settings, a pair of models;
* :mod:`~cas_plugin.numeric.monomials` -- equations as sensor coefficients times parameter
  monomials (a fit's residuals and Jacobians as matrix products);
* :mod:`~cas_plugin.numeric.compiled` -- a model as vectorised NumPy functions;
* :mod:`~cas_plugin.numeric.wrench_data` -- wrench readings of pushing contacts (``lambda_i > 0``);
* :mod:`~cas_plugin.numeric.simulation` -- parameter points, sensor points and paths;
* :mod:`~cas_plugin.numeric.fitting` -- multistart least squares, clusters, ranks;
* :mod:`~cas_plugin.numeric.identifiability` and
  :mod:`~cas_plugin.numeric.distinguishability` -- the numeric evidence;
* :mod:`~cas_plugin.numeric.symbolic` -- the symbolic verdicts (theorem base or engine);
* :mod:`~cas_plugin.numeric.findings` -- every difference, explained;
* :mod:`~cas_plugin.numeric.crosscheck` -- the checks and the run over many targets;
* :mod:`~cas_plugin.numeric.summary` -- compact summaries for reports;
* :mod:`~cas_plugin.numeric.targets` -- the library's models and pairs to check.
"""

__all__: list[str] = []
