"""Stage 2, planning (Sections IV-B, V-B): sensor footprints, the multi-UAV environment and the planners."""
