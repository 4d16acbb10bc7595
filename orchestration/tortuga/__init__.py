"""The Tortuga steering study (paper 2): what a run of the steered or vectored system says."""
