"""ogamus/agent."""
