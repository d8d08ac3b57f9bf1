# Revisited Oxford 5k, Hard protocol (ok = hard, junk = junk + easy).
extends: roxford5k
name: roxford5k_hard
aliases: []
description: Revisited Oxford 5k, Hard protocol
ground_truth:
  protocol: hard
