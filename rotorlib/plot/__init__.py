"""Plotting of rotorlib result Datasets (matplotlib is imported only inside this package)."""

from .spectrogram import plot_components, plot_order_map, plot_spectrogram, plot_waterfall
