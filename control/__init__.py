"""lunarsweep: control."""
