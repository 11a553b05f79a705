"""The robot: its spec, Pinocchio model, leg kinematics and their kernels."""
