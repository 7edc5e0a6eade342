"""granstat_csv: the built-in 'csv' source of granstat (registered through the granstat.sources entry point)."""
