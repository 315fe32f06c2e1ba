"""Input/output at the edges: results (netCDF), VTK, CSV, atomic file writes."""
