"""What users would pick instead of a reference governor, on the same robots and worlds.

- ``cbf_qp``: an exponential-CBF quadratic-program safety filter for x^(n) = u.
- ``carrot``: a point moving along the path at a set speed (constant-speed tracking's reference).
- ``run``: each method on one scenario; ``compare``: the comparison's figures per run.
"""
