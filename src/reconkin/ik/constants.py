"""The constants of the Levenberg–Marquardt iteration, shared by the Python iteration
(:mod:`reconkin.ik.iteration`) and the compiled one (:mod:`reconkin.ik.compiled`)."""

#: Iterations of one attempt (the first one and every restart).
DEFAULT_MAX_ITERATIONS = 100
#: Restarts after the first attempt (next-nearest seeds of the table, then random).
DEFAULT_RESTARTS = 20

#: A step's joints at a limit that it pushes outwards are held there (their columns
#: zeroed, the step solved again): the projected step of a box-constrained LM.
_ACTIVE_SET = True
_MU0 = 1.0            # initial damping factor μ
_BIAS = 1e-8            # b: smallest damping (dimensionless, scaled units)
_MU_MIN, _MU_MAX = 1e-6, 1e12   # bounds of the damping factor μ (λ = μ (E + b))
_STALL_STEPS = 8        # iterations without a 1e-4 relative decrease of E: a stall
_WINDOW = 10            # ... or E not halved over a window of this many iterations
