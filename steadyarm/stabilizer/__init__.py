"""Base stabilizer, low rate [0035]-[0044]: base evaluator, arm evaluator, torque modeler."""

from steadyarm.stabilizer.arm_evaluator import AllowableArmForceSet, evaluate_arm
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet, BaseEvaluator
from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel, TorqueModeler, torque_limit_model

__all__ = [
    "AllowableArmForceSet",
    "AllowableBaseWrenchSet",
    "BaseEvaluator",
    "ContactWrenchSet",
    "TorqueLimitModel",
    "TorqueModeler",
    "evaluate_arm",
    "torque_limit_model",
]
