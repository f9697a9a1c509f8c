"""Skill objectives and exploration terms: the two parts of every method's reward (paper Eq. 4,
Section 6), r = r_skill + r_explore.

An objective (``base.Objective``) owns its networks and optimiser state, takes one gradient
step on a replay batch and returns both terms of its reward (``base.Reward``): DIAYN, LSD and
UPSIDE have no r_explore; DISDAIN's is the ensemble disagreement, SMM's the density term,
APS's the particle entropy. DISCO-DANCE's guide term (``guide.GuideBonus``) is one more
r_explore, computed from the policy. ``training/update.py`` adds them up, in one place.
"""
