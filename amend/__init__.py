"""AMEND on ETH-UCY; importing it pins torch's CPU kernels first (amend/kernels.py)."""

from amend.kernels import pin

pin()
