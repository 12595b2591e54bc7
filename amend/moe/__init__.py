"""AMEND's mixture of experts (DESIGN §5): clusters, experts, ranking, router, routing."""
