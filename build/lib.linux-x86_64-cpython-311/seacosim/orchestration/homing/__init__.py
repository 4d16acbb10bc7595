"""The MEDUSA homing study (paper 1): the closed loop written once, the batch engine, metrics,
the GA design of the Fourier law, sweeps, figures and the main job."""
