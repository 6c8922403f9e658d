"""Entry point of `panel serve dashboard`: builds the app for each session (nothing else lives here)."""
import threading

from dashboard.app import build
from engine.transient import runner

# JIT warm-up once per server process (runner.warm_up returns at once after the first), off the session's
# thread, so the first Run does not pay for compilation or the cache load.
threading.Thread(target=runner.warm_up, daemon=True, name="detf-warm-up").start()
build().servable()
