"""Plotting: data in, (fig, axes) out. One module per figure; shared style in style.py."""
