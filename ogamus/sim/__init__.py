"""ogamus/sim."""
