"""ogamus/eval."""
