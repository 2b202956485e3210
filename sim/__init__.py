"""lunarsweep: sim."""
