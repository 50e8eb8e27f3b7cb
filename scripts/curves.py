"""What scripts/stable.py and scripts/plant.py read off a learning curve."""


def max_fall(curve, after=10):
    """Largest fall below the best so far, relative, over collections after `after`."""
    best, fall = float("-inf"), 0.0
    for i, x in enumerate(curve, start=1):
        best = max(best, x)
        if i > after:
            fall = max(fall, (best - x) / abs(best))
    return fall
