"""ogamus/mapping."""
