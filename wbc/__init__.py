"""lunarsweep: wbc."""
