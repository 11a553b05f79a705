name: hind
description: >-
  Hind-legged quadruped gait K_H (not printed in the paper; the ERRATA
  reconstruction). The front legs 1 and 2 are held raised at pi/2; legs
  3-6 swing one at a time (order 4 -> 5 -> 3 -> 6), duty factor 3/4.
  Period 2.4 s: the body must shift back by up to ~0.3 m while a middle leg
  swings and forward again for the rear legs, the slowest body motion of the
  library.
period: 2.4
legs: [1, 2, 3, 4, 5, 6]
keyframes:
  - [pi/2, pi/2, 4pi/3, 0, 5pi/3, pi]
  - [pi/2, pi/2, 5pi/3, pi, 0, 4pi/3]
  - [pi/2, pi/2, 0, 4pi/3, pi, 5pi/3]
  - [pi/2, pi/2, pi, 5pi/3, 4pi/3, 0]
