"""seacosim: FMI co-simulation components for underwater vehicles."""

__version__ = "0.1.0"
