"""granstat's YADE source (``source="yade"``): text, VTK and live-session contacts of YADE scenes."""
