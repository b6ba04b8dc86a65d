"""Pieces shared by the env and the algorithms: observation layout, layers, buffers, urgency."""
