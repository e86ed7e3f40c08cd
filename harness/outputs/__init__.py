"""What a run leaves behind: its summary metrics (metrics), its CSV and JSON files (results), its figures (plots) and its animation (animate)."""
