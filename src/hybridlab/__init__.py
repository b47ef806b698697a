"""hybridlab: real-time hybrid testing and structural control experiments."""

from hybridlab._kernel_cache import configure_kernel_cache

__version__ = "0.3.0"

configure_kernel_cache()
