"""What keeps a step valid or undoes part of it: folds, crossings of the foil through itself and
the enclosure of every cloud point. Depends on geometry/ (and on constraints/ for what counts as
one sheet of foil).
"""
