"""Topology changes between steps: splitting stretched edges, collapsing fin edges and the final
edge flips, each checked against the current foil and the recorded frames. Depends on geometry/.
"""
