"""AGH planar biped control stack."""
