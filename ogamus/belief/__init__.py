"""ogamus/belief."""
