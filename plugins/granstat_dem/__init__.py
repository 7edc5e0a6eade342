"""granstat_dem: the built-in 'dem' source of granstat (registered through the granstat.sources entry point)."""
