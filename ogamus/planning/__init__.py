"""ogamus/planning."""
