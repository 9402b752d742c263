"""ogamus/learning."""
