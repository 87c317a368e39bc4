"""Walking patterns: the thesis' cycloidal gait (chapter 4) and its joint references; Kajita's preview control.

The preview control is :mod:`naodyn.gait.preview`, imported on its own: ``from naodyn.gait import preview``.

Modules: :mod:`~naodyn.gait.laws` (the cycloidal bump, ramp and pelvis advance of one step),
:mod:`~naodyn.gait.gait_parameters` (:class:`GaitParameters`, Tables 6.1 and 7.1, TOML files),
:mod:`~naodyn.gait.reach` (whether the legs reach a walk), :mod:`~naodyn.gait.walking_pattern` (the steps and the
Cartesian pattern) and :mod:`~naodyn.gait.leg_references` (the joint references by IK). Their public names are
re-exported here::

    from naodyn import gait
    refs = gait.references(gait.TABLE_6_1, dt=1e-3)
"""

from naodyn.gait.gait_parameters import TABLE_6_1, TABLE_7_1, TABLES, GaitParameters, load_parameters, parameters
from naodyn.gait.laws import ADVANCE_LAWS, advance, bump, ramp
from naodyn.gait.leg_references import References, ik_model, joint_references, limit_report, references
from naodyn.gait.walking_pattern import Pattern, Step, double_support, pattern, step_pattern, walk

__all__ = [
    "ADVANCE_LAWS",
    "GaitParameters",
    "Pattern",
    "References",
    "Step",
    "TABLES",
    "TABLE_6_1",
    "TABLE_7_1",
    "advance",
    "bump",
    "double_support",
    "ik_model",
    "joint_references",
    "limit_report",
    "load_parameters",
    "parameters",
    "pattern",
    "ramp",
    "references",
    "step_pattern",
    "walk",
]
