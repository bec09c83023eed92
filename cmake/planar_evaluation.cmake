# planar evaluation: predictors (oracle, geometric), the evaluate_planar report (IoU, SGT).
