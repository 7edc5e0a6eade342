"""granstat_lammps: the built-in 'lammps' source of granstat (registered through the granstat.sources entry point)."""
