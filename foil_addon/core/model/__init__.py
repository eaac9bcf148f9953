"""The paper's model: the cloud in its unit frame, the Fibonacci-sphere foil, the levels of
resolution, the obstacles the foil rests on, the forces (springs, pressure, Appendix A) and the
integrators. Depends on geometry/ only.
"""
