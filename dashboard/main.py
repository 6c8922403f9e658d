"""Entry point of `panel serve dashboard`: builds the app for each session and serves it (nothing else here)."""
from dashboard.app import build

build().servable()
