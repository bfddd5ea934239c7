"""Every result figure of the paper, each drawn by a short function of the public API."""
