"""The paper's reported numbers (NeurIPS 2023, its Tables 1(a), 1(b), 2 and 3), to compare against."""

# Table 1(a): state coverage (%) on the 2D mazes, mean and std over 10 seeds.
TABLE1 = {
    "diayn": {"empty": (100.00, 0.00), "y": (69.80, 5.39), "w": (71.50, 5.10), "s": (52.80, 5.13),
              "bottleneck": (52.40, 3.77)},
    "smm": {"empty": (100.00, 0.00), "y": (89.20, 5.80), "w": (73.40, 6.15), "s": (55.00, 5.59),
            "bottleneck": (54.80, 5.11)},
    "aps": {"empty": (97.90, 3.75), "y": (90.00, 5.51), "w": (81.50, 11.31), "s": (80.20, 5.88),
            "bottleneck": (61.90, 10.55)},
    "disdain": {"empty": (100.00, 0.00), "y": (87.20, 6.81), "w": (85.00, 8.69), "s": (61.30, 7.04),
                "bottleneck": (61.70, 4.85)},
    "upside": {"empty": (99.00, 9.25), "y": (88.20, 19.39), "w": (90.20, 6.15), "s": (69.90, 7.63),
               "bottleneck": (78.90, 13.69)},
    "disco-dance": {"empty": (100.00, 0.00), "y": (99.10, 1.66), "w": (98.30, 2.62), "s": (88.50, 6.45),
                    "bottleneck": (86.30, 17.01)},
}
TABLE1_METHODS = ("diayn", "smm", "aps", "disdain", "upside", "disco-dance")
TABLE1_MAZES = ("empty", "y", "w", "s", "bottleneck")

# Table 2: model components on Bottleneck.
TABLE2 = {"disco-dance": (86.30, 17.01), "disco-dance+no-guide-coef": (76.75, 13.05),
          "disco-dance+no-random-walk": (70.30, 10.72), "diayn": (52.40, 3.77)}
TABLE2_ROWS = {"disco-dance": "DISCO-DANCE", "disco-dance+no-guide-coef": "DISCO-DANCE w/o guide coef",
               "disco-dance+no-random-walk": "DISCO-DANCE w/o random walk", "diayn": "DIAYN (no exploration reward)"}

# Table 1(b): state coverage (buckets visited out of 100) on the Ant mazes, 10 seeds.
TABLE1B = {
    "diayn": {"ant/empty": (72.70, 10.95), "ant/u": (46.80, 8.41), "ant/pi": (22.50, 3.34)},
    "smm": {"ant/empty": (99.50, 0.84), "ant/u": (58.90, 8.23), "ant/pi": (25.40, 4.97)},
    "aps": {"ant/empty": (83.10, 24.80), "ant/u": (59.60, 5.85), "ant/pi": (26.30, 7.68)},
    "disdain": {"ant/empty": (70.10, 4.97), "ant/u": (45.80, 4.98), "ant/pi": (22.90, 2.88)},
    "upside": {"ant/empty": (74.50, 6.22), "ant/u": (63.60, 11.58), "ant/pi": (29.90, 2.42)},
    "disco-dance": {"ant/empty": (98.90, 1.85), "ant/u": (68.30, 4.47), "ant/pi": (39.00, 4.85)},
}
ANT_MAZES = ("ant/empty", "ant/u", "ant/pi")
# Table 3: r_skill with and without the guide reward on Ant Pi (its LSD stds, 3.34 both, equal
# DIAYN's: possibly a copy error in the paper).
TABLE3 = {"diayn": (22.50, 3.34), "disco-dance": (39.00, 4.85), "lsd": (38.80, 3.34), "lsd-disco": (45.80, 3.34)}
TABLE3_ROWS = {"diayn": "DIAYN", "disco-dance": "DIAYN + r_guide (DISCO-DANCE)", "lsd": "LSD",
               "lsd-disco": "LSD + r_guide"}

# The budgets behind them (Appendix D.3), env steps per seed; and the paper's seed count.
BUDGET = {"empty": 2_000_000, "y": 2_000_000, "w": 2_000_000, "s": 2_000_000, "bottleneck": 5_000_000,
          "ant/empty": 5_000_000, "ant/u": 5_000_000, "ant/pi": 5_000_000}
SEEDS = 10
NAMES = {"diayn": "DIAYN", "smm": "SMM", "aps": "APS", "disdain": "DISDAIN", "upside": "UPSIDE",
         "disco-dance": "DISCO-DANCE", "lsd": "LSD", "lsd-disco": "LSD + guide"}
