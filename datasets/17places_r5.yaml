# 17Places with the paper's default localisation radius of 5 frames (supplementary section 9.4).
extends: 17places
name: 17places_r5
aliases: []
description: 17Places; positives = reference frames i-5..i+5 (the paper's default)
ground_truth:
  window: 5
