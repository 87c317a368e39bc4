"""Walking patterns: the thesis' cycloidal gait of chapter 4 and its joint references (``cycloid``), and Kajita's
ZMP preview control (``preview``)."""
