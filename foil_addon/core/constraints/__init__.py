"""What acts on positions after integration: contacts with the cloud, snapping, tangential
smoothing, self-collision, the optional attraction. Depends on geometry/ only.
"""
