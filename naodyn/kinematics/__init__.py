"""Leg kinematics of the thesis chain: closed-form inverse kinematics refined with Pinocchio, the velocity model of
eqs. 3.11–3.14, joint-limit excursions and the support switch (``ik``)."""
