"""Homing controllers: each folder holds one control law (model.py) and its FMU."""
