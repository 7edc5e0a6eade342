"""granstat's Project Chrono sources: DEM-Engine (``source="deme"``) and Chrono::GPU (``source="chrono"``) contact CSVs."""
