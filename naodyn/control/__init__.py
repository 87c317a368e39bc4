"""Joint-space tracking controllers: the thesis PID (eq. 5.1), PD + gravity and computed torque (``joint_space``)."""
