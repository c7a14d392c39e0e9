"""CL's coordinated region (step 2 of :mod:`.cl`): the centres read off the off-line phase's
robot-robot collision counts by a statistical rule with threshold delta (the paper's "center
of coordinated states"), and the region C of every cell within R/2 grid steps of a centre.

The rules are the values of :attr:`~coordlearn.learners.cl.CLOptions.centre_rule`; why the
default is ``peak`` (each rule's region sizes against those of Tables II and III) is in the
reproduction notes, ``book/notes.md``, section 4.  The functions are compiled helpers that
:func:`~coordlearn.learners.cl.cl_loop` inlines (they allocate nothing).
"""

from __future__ import annotations

from coordlearn.compiled import helper

#: How the centres are read off the off-line collision counts (threshold delta).
CENTRE_RULES = ("peak", "cover", "mass", "share_total", "share_max")
#: The codes of ``rule`` in :func:`find_centres` (indices among CENTRE_RULES, :func:`code`).
RULE_PEAK, RULE_MASS, RULE_SHARE_TOTAL, RULE_SHARE_MAX = (
    CENTRE_RULES.index(rule) for rule in ("peak", "mass", "share_total", "share_max")
)


@helper
def region_mass(centres, counts, dist, radius):
    """The collisions counted in the cells within radius / 2 of a centre."""
    n = counts.shape[0]
    acc = 0.0
    for s in range(n):
        for z in range(n):
            if centres[z] and dist[s, z] >= 0 and 2 * dist[s, z] <= radius:
                acc += counts[s]
                break
    return acc


@helper
def find_centres(counts, delta, rule, dist, radius, centres):
    """Mark the centre cells in ``centres`` from the collision ``counts``; return how many.

    ``rule`` indexes :data:`CENTRE_RULES` (see :class:`CLOptions`); ties go to the lower cell
    index.  No collision gives no centre.
    """
    n = counts.shape[0]
    total = 0.0
    top = 0.0
    for s in range(n):
        centres[s] = False
        total += counts[s]
        if counts[s] > top:
            top = counts[s]
    if total <= 0.0:
        return 0
    tol = 1.0 - 1e-12
    m = 0
    if rule == RULE_PEAK or rule == RULE_SHARE_TOTAL or rule == RULE_SHARE_MAX:  # one threshold
        if rule == RULE_PEAK:
            threshold = delta * top
        elif rule == RULE_SHARE_TOTAL:
            threshold = (1.0 - delta) * total
        else:
            threshold = (1.0 - delta) * top
        for s in range(n):
            if counts[s] > 0.0 and counts[s] >= threshold * tol:
                centres[s] = True
                m += 1
        return m
    if rule == RULE_MASS:  # mass: the fewest cells holding delta of the collisions
        acc = 0.0
        for _ in range(n):
            if acc >= delta * total * tol:
                break
            # the most collisions among the cells not yet taken, ties to the lower index (a
            # selection rather than a sort: the loop that calls this cannot allocate)
            best = -1
            for s in range(n):
                if not centres[s] and (best < 0 or counts[s] > counts[best]):
                    best = s
            centres[best] = True
            acc += counts[best]
            m += 1
        return m
    # cover: greedily add the centre whose region adds most, until the region holds delta
    covered = 0.0
    while covered < delta * total * tol:
        best = -1
        best_mass = covered
        for z in range(n):
            if centres[z]:
                continue
            centres[z] = True
            v = region_mass(centres, counts, dist, radius)
            centres[z] = False
            if v > best_mass:
                best_mass = v
                best = z
        if best < 0:
            break
        centres[best] = True
        covered = best_mass
        m += 1
    return m


@helper
def mark_region(centres, dist, radius, region):
    """C: every cell within radius / 2 grid steps of a centre; return |C|."""
    n = centres.shape[0]
    c = 0
    for s in range(n):
        region[s] = False
        for z in range(n):
            if centres[z] and dist[s, z] >= 0 and 2 * dist[s, z] <= radius:
                region[s] = True
                break
        if region[s]:
            c += 1
    return c
