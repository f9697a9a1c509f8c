"""The discrete skill set and the guide-skill selection."""
