"""Entry point of `panel serve dashboard`: builds the app for each session (nothing else lives here)."""
from dashboard.app import build

build().servable()
