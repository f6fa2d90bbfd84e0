"""``python -m cubearm.can``: simulated PowerCube modules on a bus, in real time (another
process can then be the host), e.g. ``python -m cubearm.can --interface socketcan --channel vcan0``."""

from .sim import main

raise SystemExit(main())
