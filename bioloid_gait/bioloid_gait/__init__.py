"""Bioloid humanoid gait stack."""
