"""The thesis' Euler–Lagrange model (eqs. 3.15–3.54) derived in SymPy: the expression engine (``program``), the chain
description (``serial_chain``), the thesis chain and its printed errata (``thesis``), the Lagrangian of a serial chain
(``lagrange``), its generated numeric functions (``generated``), their on-disk cache (``cache``, its files
``entry_files``, its independent numeric check ``reference``) and the comparison with Pinocchio (``crosscheck``)."""
