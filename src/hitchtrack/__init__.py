"""hitchtrack: keep an agricultural robot's implement, not just its centre, on the path."""

__version__ = "0.1.0"
