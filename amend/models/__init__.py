"""Backbones behind one interface (amend.models.registry.Backbone)."""
