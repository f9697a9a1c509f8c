"""Agents: networks, the SAC core and the reward equations."""
