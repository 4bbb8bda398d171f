"""Online fault accommodation (the module moved into this package; split in the next commit)."""

from faultarm.accommodation.supervisor import *  # noqa: F403
from faultarm.accommodation.supervisor import EVENT_KINDS, __all__  # noqa: F401
