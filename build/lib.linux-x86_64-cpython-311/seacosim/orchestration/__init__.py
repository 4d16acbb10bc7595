"""Generic co-simulation over fmpy: SSP systems, the fixed-step master, executors. Knows no vehicle;
the MEDUSA homing study sits in `homing/`."""
