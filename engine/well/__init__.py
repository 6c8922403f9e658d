"""The well and what is in it: the trajectory, the drill string, the mud, and the oscillator as the rig
runs it (its hydraulics). Values, not analyses: everything else reads these."""
