"""Closed-loop simulation with Pinocchio: the support-rooted chain (``chain``), the floating-base NAO on its soles
(``floating_base``, walked by ``wholebody``), the sole contact model both use (``contact``) and their shared
implicit-PD step (``integrators``)."""
