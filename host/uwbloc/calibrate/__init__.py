"""Anchor self-localization on the host (seed 4.3): talk to the base station over serial
(`link`), average and filter the anchor-to-anchor distances (`pairs`), place the anchors in the
reference frame (`geometry`: closed form for the reference anchors, the three-variable solver
for the others), refine everything together (`refine`), estimate antenna-delay offsets when the
pairs allow it (`delays`), move the frame (`frame`: mirror, offsets), and report (`report`).
`solve.calibrate()` runs the whole chain on a list of readings."""
