"""Input and output: maps, netCDF files of grid fields."""
