"""Shared conventions of the biped stack."""
