"""Plant-side components: each folder holds one model (model.py) and its FMU."""
