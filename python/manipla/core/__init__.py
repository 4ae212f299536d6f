"""What every manipla package needs: the cache folder, logging set-up, the error base classes."""

from .cache import cache_folder
from .errors import InputError, ManiplaError
from .log import log_to_stderr
from .outcome import Status

__all__ = ["InputError", "ManiplaError", "Status", "cache_folder", "log_to_stderr"]
