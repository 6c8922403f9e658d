"""Torque and drag (statics): the soft-string model, buckling, the broomstick chart, friction calibration
from measured hookloads, and slack-off WOB transfer / lock-up."""
