"""kicklab: learn, measure and compare kicks of a simulated NAO with toes on PyBullet."""

__version__ = "0.1.0"
