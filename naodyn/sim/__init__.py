"""Closed-loop simulation with Pinocchio: the support-rooted chain (``chain``), K chain walks in lockstep (``batch``),
the floating-base NAO on its soles (``wholebody``), their shared implicit-PD step (``integrators``) and the one walk
result they return (``result``)."""
