"""The constrained solve (paper eqs. 1-3): the cheapest deterministic policy that meets QA bounds.

:mod:`.methods` is the entry point and chooses among the exact methods: the label-setting path
search (:mod:`.paths`), the branch-and-bound over the occupation LP (:mod:`.branch`,
:mod:`.branch_search`) and HiGHS on the MILP (:mod:`.milp`), helped by MIP starts
(:mod:`.starts`) and the Lagrangian sweep (:mod:`.lagrange`); :mod:`.penalties` holds the soft
constraints' objective they all share.
"""
