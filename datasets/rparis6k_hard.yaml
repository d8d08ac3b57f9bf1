# Revisited Paris 6k, Hard protocol (ok = hard, junk = junk + easy).
extends: rparis6k
name: rparis6k_hard
aliases: []
description: Revisited Paris 6k, Hard protocol
ground_truth:
  protocol: hard
