name: tetrapod
description: >-
  Tetrapod gait, paper eq. (3) K_TT. Two legs swing at a time (pairs
  {1, 4}, {3, 6}, {2, 5}), four feet always down; duty factor 2/3. Period
  1.5 s: three swings of 0.5 s each, between the tripod's pace and the
  wave's, and stable with the body centred.
period: 1.5
legs: [1, 2, 3, 4, 5, 6]
keyframes:
  - [0, pi, 3pi/2, 0, pi, 3pi/2]
  - [pi, 3pi/2, 0, pi, 3pi/2, 0]
  - [3pi/2, 0, pi, 3pi/2, 0, pi]
