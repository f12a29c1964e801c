"""organoid: the 3D surface-tension vertex model of small organoids."""
__version__ = "0.1.0"
