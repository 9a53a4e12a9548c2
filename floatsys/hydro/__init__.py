"""Frequency-domain hydrodynamic data, radiation impulse responses and state-space fits."""
