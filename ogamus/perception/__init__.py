"""ogamus/perception."""
