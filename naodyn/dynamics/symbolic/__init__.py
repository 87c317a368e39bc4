"""The thesis' Euler–Lagrange model (eqs. 3.15–3.54) derived in SymPy: the expression engine (``program``), the
Lagrangian of a serial chain (``lagrange``), its on-disk cache (``cache``) and the comparison with Pinocchio
(``crosscheck``)."""
