"""hybridlab: real-time hybrid testing and structural control experiments."""

__version__ = "0.1.0"
