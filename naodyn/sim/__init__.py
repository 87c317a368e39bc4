"""Closed-loop simulation with Pinocchio: the support-rooted chain (``chain``) and the floating-base NAO on its
soles (``wholebody``)."""
